"""One typed method per operation of vibration-service.

Each method takes the fields of its operation's JSON request (required ones
positionally or by name, optional ones by name; None leaves a field out)
and returns the answer as a dictionary shaped like the JSON answer, numeric
arrays as numpy arrays. The fields, their units and their rules are in the
service's OpenAPI document (`/openapi.json`, or `/docs`); the test of this
package checks that the methods and the document agree.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence, Union

import numpy as np

# a numeric array: a list, a tuple or a numpy array
ArrayLike = Union[Sequence[Any], np.ndarray]


class Operations:
    """The operations; `_post` is the transport (see `Client`)."""

    def _post(
        self,
        path: str,
        fields: dict[str, Any],
        columnar: bool = False,
        records: bool = False,
    ) -> dict[str, Any]:
        raise NotImplementedError

    def design_absorber(
        self,
        primary: Mapping[str, Any],
        target_frequency: Mapping[str, Any],
        *,
        absorber_mass: float | None = None,
        tuning: Any | None = None,
        mass_ratio: Any | None = None,
    ) -> dict[str, Any]:
        """Designs a tuned vibration absorber for a primary mass on a spring (`POST /v1/design/absorber`)."""
        return self._post("/v1/design/absorber", {"absorber_mass": absorber_mass, "primary": primary, "target_frequency": target_frequency, "tuning": tuning, "mass_ratio": mass_ratio})

    def design_suspension(
        self,
        limit: Mapping[str, Any],
        mass: float,
        max_magnification: float,
    ) -> dict[str, Any]:
        """Designs a base-excited suspension for a peak and a limit (`POST /v1/design/suspension`)."""
        return self._post("/v1/design/suspension", {"limit": limit, "mass": mass, "max_magnification": max_magnification})

    def dof_count(
        self,
        dimension: int,
        *,
        constraints: int | None = None,
        joints: ArrayLike | None = None,
        particles: int | None = None,
        rigid_bodies: int | None = None,
    ) -> dict[str, Any]:
        """Counts the degrees of freedom of rigid bodies and particles (`POST /v1/dof-count`)."""
        return self._post("/v1/dof-count", {"constraints": constraints, "dimension": dimension, "joints": joints, "particles": particles, "rigid_bodies": rigid_bodies})

    def harmonic(
        self,
        frequency: Mapping[str, Any],
        *,
        displacement_amplitude: float | None = None,
        velocity_amplitude: float | None = None,
        acceleration_amplitude: float | None = None,
    ) -> dict[str, Any]:
        """Displacement, velocity and acceleration amplitudes from any one of them (`POST /v1/harmonic`)."""
        return self._post("/v1/harmonic", {"displacement_amplitude": displacement_amplitude, "frequency": frequency, "velocity_amplitude": velocity_amplitude, "acceleration_amplitude": acceleration_amplitude})

    def identify_free_decay(
        self,
        *,
        log_decrement: float | None = None,
        period_s: float | None = None,
        static_test: Any | None = None,
        peaks: ArrayLike | None = None,
        signal: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Natural frequency and damping ratio from a free decay (`POST /v1/identify/free-decay`)."""
        return self._post("/v1/identify/free-decay", {"log_decrement": log_decrement, "period_s": period_s, "static_test": static_test, "peaks": peaks, "signal": signal}, columnar=True, records=True)

    def identify_frf(
        self,
        frf: Mapping[str, Any],
        *,
        diagram: bool | None = None,
        max_order: int | None = None,
        modes: int | None = None,
        poles: ArrayLike | None = None,
        range: ArrayLike | None = None,
        reconstruct: bool | None = None,
        refine: bool | None = None,
    ) -> dict[str, Any]:
        """Experimental modal analysis of measured FRFs (`POST /v1/identify/frf`)."""
        return self._post("/v1/identify/frf", {"diagram": diagram, "frf": frf, "max_order": max_order, "modes": modes, "poles": poles, "range": range, "reconstruct": reconstruct, "refine": refine}, columnar=True, records=True)

    def identify_frf_estimate(
        self,
        inputs: Any,
        outputs: Any,
        *,
        detrend: bool | None = None,
        estimator: str | None = None,
        input_window: Mapping[str, Any] | None = None,
        overlap: float | None = None,
        quantity: str | None = None,
        sample_rate: Mapping[str, Any] | None = None,
        segment: int | None = None,
        time_s: ArrayLike | None = None,
        window: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """FRFs from measured force and response records (`POST /v1/identify/frf-estimate`)."""
        return self._post("/v1/identify/frf-estimate", {"detrend": detrend, "estimator": estimator, "input_window": input_window, "inputs": inputs, "outputs": outputs, "overlap": overlap, "quantity": quantity, "sample_rate": sample_rate, "segment": segment, "time_s": time_s, "window": window}, columnar=True, records=True)

    def identify_half_power(
        self,
        response: Mapping[str, Any],
        *,
        static_test: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Natural frequency and damping from a measured resonance curve (`POST /v1/identify/half-power`)."""
        return self._post("/v1/identify/half-power", {"response": response, "static_test": static_test}, records=True)

    def identify_operational(
        self,
        outputs: Any,
        *,
        method: Mapping[str, Any] | None = None,
        modes: int | None = None,
        poles: ArrayLike | None = None,
        range: ArrayLike | None = None,
        sample_rate: Mapping[str, Any] | None = None,
        time_s: ArrayLike | None = None,
        unit: str | None = None,
    ) -> dict[str, Any]:
        """Modes from response records alone: SSI or FDD (`POST /v1/identify/operational`)."""
        return self._post("/v1/identify/operational", {"method": method, "modes": modes, "outputs": outputs, "poles": poles, "range": range, "sample_rate": sample_rate, "time_s": time_s, "unit": unit}, columnar=True, records=True)

    def mdof_forced_response(
        self,
        force: Mapping[str, Any],
        frequency: Mapping[str, Any],
        model: Mapping[str, Any],
        *,
        outputs: ArrayLike | None = None,
        time: Any | None = None,
    ) -> dict[str, Any]:
        """Steady-state response to harmonic forces at one frequency (`POST /v1/mdof/forced-response`)."""
        return self._post("/v1/mdof/forced-response", {"force": force, "frequency": frequency, "model": model, "outputs": outputs, "time": time}, columnar=True)

    def mdof_free_response(
        self,
        initial: Mapping[str, Any],
        model: Mapping[str, Any],
        time: Mapping[str, Any],
        *,
        outputs: ArrayLike | None = None,
        quantities: ArrayLike | None = None,
    ) -> dict[str, Any]:
        """Free vibration of a many-DOF model from initial conditions (`POST /v1/mdof/free-response`)."""
        return self._post("/v1/mdof/free-response", {"initial": initial, "model": model, "outputs": outputs, "quantities": quantities, "time": time}, columnar=True)

    def mdof_response(
        self,
        model: Mapping[str, Any],
        *,
        distribution: ArrayLike | None = None,
        forces: Mapping[str, Any] | None = None,
        initial: Mapping[str, Any] | None = None,
        input: str | None = None,
        load: Mapping[str, Any] | None = None,
        outputs: ArrayLike | None = None,
        time: Any | None = None,
    ) -> dict[str, Any]:
        """A many-DOF model under any load in time (`POST /v1/mdof/response`)."""
        return self._post("/v1/mdof/response", {"distribution": distribution, "forces": forces, "initial": initial, "input": input, "load": load, "model": model, "outputs": outputs, "time": time}, columnar=True, records=True)

    def mdof_sweep(
        self,
        force: Mapping[str, Any],
        frequencies: Mapping[str, Any],
        model: Mapping[str, Any],
        *,
        outputs: ArrayLike | None = None,
        quantity: Any | None = None,
        extrema: bool | None = None,
    ) -> dict[str, Any]:
        """Many-DOF steady-state response over a frequency grid (`POST /v1/mdof/sweep`)."""
        return self._post("/v1/mdof/sweep", {"force": force, "frequencies": frequencies, "model": model, "outputs": outputs, "quantity": quantity, "extrema": extrema}, columnar=True)

    def modal(
        self,
        model: Mapping[str, Any],
        *,
        modes: int | None = None,
        normalization: Any | None = None,
        shapes: bool | None = None,
    ) -> dict[str, Any]:
        """Natural frequencies, mode shapes, and damped complex modes (`POST /v1/modal`)."""
        return self._post("/v1/modal", {"model": model, "modes": modes, "normalization": normalization, "shapes": shapes}, columnar=True, records=True)

    def modal_mac(
        self,
        a: Any,
        *,
        b: Any | None = None,
    ) -> dict[str, Any]:
        """The modal assurance criterion of two sets of mode shapes (`POST /v1/modal/mac`)."""
        return self._post("/v1/modal/mac", {"a": a, "b": b}, columnar=True)

    def random_response(
        self,
        psd: Mapping[str, Any],
        *,
        system: Mapping[str, Any] | None = None,
        model: Mapping[str, Any] | None = None,
        input: str | None = None,
        distribution: ArrayLike | None = None,
        outputs: ArrayLike | None = None,
        frequencies: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The response of a linear model to a stationary random input (`POST /v1/random/response`)."""
        return self._post("/v1/random/response", {"psd": psd, "system": system, "model": model, "input": input, "distribution": distribution, "outputs": outputs, "frequencies": frequencies}, columnar=True)

    def sdof_forced_response(
        self,
        excitation: Mapping[str, Any],
        system: Mapping[str, Any],
        *,
        equilibrium: Any | None = None,
        initial: Any | None = None,
        time: Any | None = None,
    ) -> dict[str, Any]:
        """Response to a harmonic force, base motion or rotating unbalance (`POST /v1/sdof/forced-response`)."""
        return self._post("/v1/sdof/forced-response", {"equilibrium": equilibrium, "excitation": excitation, "initial": initial, "system": system, "time": time}, columnar=True)

    def sdof_free_response(
        self,
        initial: Mapping[str, Any],
        system: Mapping[str, Any],
        time: Mapping[str, Any],
        *,
        equilibrium: Any | None = None,
    ) -> dict[str, Any]:
        """Free vibration from initial conditions, in every damping regime (`POST /v1/sdof/free-response`)."""
        return self._post("/v1/sdof/free-response", {"equilibrium": equilibrium, "initial": initial, "system": system, "time": time}, columnar=True)

    def sdof_linearize(
        self,
        coordinate: str,
        inertia: str,
        potential: str,
        range: ArrayLike,
        *,
        grid_points: int | None = None,
        parameters: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Equilibria of T = ½ a(q) q̇², V(q) in a range, each linearised (`POST /v1/sdof/linearize`)."""
        return self._post("/v1/sdof/linearize", {"coordinate": coordinate, "grid_points": grid_points, "inertia": inertia, "parameters": parameters, "potential": potential, "range": range})

    def sdof_properties(
        self,
        system: Mapping[str, Any],
    ) -> dict[str, Any]:
        """Natural frequency, damping ratio, regime, log decrement, Q and peak (`POST /v1/sdof/properties`)."""
        return self._post("/v1/sdof/properties", {"system": system})

    def sdof_response(
        self,
        load: Mapping[str, Any],
        system: Mapping[str, Any],
        *,
        initial: Mapping[str, Any] | None = None,
        input: str | None = None,
        time: Any | None = None,
    ) -> dict[str, Any]:
        """The response of a single DOF to any load in time (`POST /v1/sdof/response`)."""
        return self._post("/v1/sdof/response", {"initial": initial, "input": input, "load": load, "system": system, "time": time}, columnar=True, records=True)

    def sdof_sweep(
        self,
        excitation: Mapping[str, Any],
        frequencies: Mapping[str, Any],
        system: Mapping[str, Any],
        *,
        quantity: Any | None = None,
    ) -> dict[str, Any]:
        """SDOF steady-state response over a frequency grid (`POST /v1/sdof/sweep`)."""
        return self._post("/v1/sdof/sweep", {"excitation": excitation, "frequencies": frequencies, "quantity": quantity, "system": system}, columnar=True)

    def signal_features(
        self,
        signal: Mapping[str, Any],
    ) -> dict[str, Any]:
        """Mean, RMS, peak-to-peak, period and dominant frequency of a signal (`POST /v1/signal/features`)."""
        return self._post("/v1/signal/features", {"signal": signal}, records=True)

    def spectrum_response(
        self,
        periods: Mapping[str, Any],
        record: Mapping[str, Any],
        *,
        damping_ratios: ArrayLike | None = None,
    ) -> dict[str, Any]:
        """The response spectrum of a ground acceleration record (`POST /v1/spectrum/response`)."""
        return self._post("/v1/spectrum/response", {"periods": periods, "record": record, "damping_ratios": damping_ratios}, columnar=True, records=True)

    def spectrum_shock(
        self,
        frequencies: Mapping[str, Any],
        record: Mapping[str, Any],
        *,
        q: float | None = None,
    ) -> dict[str, Any]:
        """The shock response spectrum of an acceleration record (`POST /v1/spectrum/shock`)."""
        return self._post("/v1/spectrum/shock", {"frequencies": frequencies, "record": record, "q": q}, columnar=True, records=True)

