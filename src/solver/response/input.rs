//! Inputs u(t) ∈ Rᵐ of ẏ = A y + B u, as pieces on which each is
//! u(t_a + s) = c₀ + c₁ s + c_s sin Ωs + c_c cos Ωs exactly: a sampled
//! record with linear interpolation (the first-order hold of
//! `scipy.signal.lsim`), and the built-in shapes. Outside its support an
//! input is 0.

/// The coefficients of u on one piece, each of length m.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    pub constant: Vec<f64>,
    pub slope: Vec<f64>,
    pub sine: Vec<f64>,
    pub cosine: Vec<f64>,
}

impl Coefficients {
    pub fn zeros(m: usize) -> Self {
        Self {
            constant: vec![0.0; m],
            slope: vec![0.0; m],
            sine: vec![0.0; m],
            cosine: vec![0.0; m],
        }
    }

    fn clear(&mut self) {
        for v in [
            &mut self.constant,
            &mut self.slope,
            &mut self.sine,
            &mut self.cosine,
        ] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

/// A time shape f(t) that the built-in inputs scale per channel
/// (u = p f(t), p the amplitudes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// f = 1 for t ≥ t₀.
    Step { start: f64 },
    /// f = t − t₀ for t ≥ t₀ (a slope of 1 per second).
    Ramp { start: f64 },
    /// f = 1 on [t₀, t₀ + T).
    Rectangular { start: f64, duration: f64 },
    /// f = sin(π(t − t₀)/T) on [t₀, t₀ + T].
    HalfSine { start: f64, duration: f64 },
    /// f = (1 − cos(2π(t − t₀)/T))/2 on [t₀, t₀ + T].
    Haversine { start: f64, duration: f64 },
    /// f = δ(t − t₀): the state jumps by B p at t₀.
    Impulse { start: f64 },
}

/// An input of m channels.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Samples `values[channel][k]` at increasing `times[k]`, linear in
    /// between, 0 after the last instant.
    Sampled {
        times: Vec<f64>,
        values: Vec<Vec<f64>>,
    },
    /// `amplitudes[channel]` × the shape.
    Shaped { shape: Shape, amplitudes: Vec<f64> },
}

impl Input {
    /// Channels m.
    pub fn channels(&self) -> usize {
        match self {
            Input::Sampled { values, .. } => values.len(),
            Input::Shaped { amplitudes, .. } => amplitudes.len(),
        }
    }

    /// Ω of the sinusoidal part (0 when there is none).
    pub fn omega(&self) -> f64 {
        match self {
            Input::Shaped {
                shape: Shape::HalfSine { duration, .. },
                ..
            } => std::f64::consts::PI / duration,
            Input::Shaped {
                shape: Shape::Haversine { duration, .. },
                ..
            } => std::f64::consts::TAU / duration,
            _ => 0.0,
        }
    }

    /// The instants where u or its form changes: every piece starts at
    /// one of them.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Input::Sampled { times, .. } => times.clone(),
            Input::Shaped { shape, .. } => match *shape {
                Shape::Step { start } | Shape::Ramp { start } | Shape::Impulse { start } => {
                    vec![start]
                }
                Shape::Rectangular { start, duration }
                | Shape::HalfSine { start, duration }
                | Shape::Haversine { start, duration } => vec![start, start + duration],
            },
        }
    }

    /// The impulse, if any: its instant and amplitudes.
    pub fn impulse(&self) -> Option<(f64, &[f64])> {
        match self {
            Input::Shaped {
                shape: Shape::Impulse { start },
                amplitudes,
            } => Some((*start, amplitudes)),
            _ => None,
        }
    }

    /// u(t) from the right, u(t⁺) (an impulse has no value).
    pub fn value(&self, t: f64, out: &mut [f64]) {
        self.value_at(t, out, &mut 0);
    }

    /// [`Input::value`] with the cursor of [`Input::piece`]: O(1) a call
    /// along a walk forward in time (from 0 every call, a record of 10⁵
    /// samples took 3 s).
    pub fn value_at(&self, t: f64, out: &mut [f64], cursor: &mut usize) {
        let mut c = Coefficients::zeros(out.len());
        self.piece(t, &mut c, cursor);
        out.copy_from_slice(&c.constant);
        for (o, v) in out.iter_mut().zip(&c.cosine) {
            *o += v;
        }
    }

    /// The coefficients of the piece that starts at `t` (s = 0 at t),
    /// valid up to the next breakpoint. `cursor` is the index of the
    /// sample interval last used, so that a walk forward in time finds
    /// each in O(1).
    pub fn piece(&self, t: f64, c: &mut Coefficients, cursor: &mut usize) {
        c.clear();
        match self {
            Input::Sampled { times, values } => {
                let n = times.len();
                if n == 0 || t < times[0] || t >= times[n - 1] {
                    return;
                }
                while *cursor + 1 < n && times[*cursor + 1] <= t {
                    *cursor += 1;
                }
                while *cursor > 0 && times[*cursor] > t {
                    *cursor -= 1;
                }
                let k = *cursor;
                let h = times[k + 1] - times[k];
                for (ch, v) in values.iter().enumerate() {
                    let slope = (v[k + 1] - v[k]) / h;
                    c.slope[ch] = slope;
                    c.constant[ch] = v[k] + slope * (t - times[k]);
                }
            }
            Input::Shaped { shape, amplitudes } => {
                let (f0, f1, fs, fc) = shape_piece(*shape, t);
                for (ch, &p) in amplitudes.iter().enumerate() {
                    c.constant[ch] = p * f0;
                    c.slope[ch] = p * f1;
                    c.sine[ch] = p * fs;
                    c.cosine[ch] = p * fc;
                }
            }
        }
    }
}

/// The shape on the piece from t: f(t + s) = f₀ + f₁ s + f_s sin Ωs +
/// f_c cos Ωs, by sin(Ω(τ + s)) = sin Ωτ cos Ωs + cos Ωτ sin Ωs and
/// cos(Ω(τ + s)) = cos Ωτ cos Ωs − sin Ωτ sin Ωs, τ = t − t₀.
fn shape_piece(shape: Shape, t: f64) -> (f64, f64, f64, f64) {
    let inside = |start: f64, duration: f64| t >= start && t < start + duration;
    match shape {
        Shape::Step { start } if t >= start => (1.0, 0.0, 0.0, 0.0),
        Shape::Ramp { start } if t >= start => (t - start, 1.0, 0.0, 0.0),
        Shape::Rectangular { start, duration } if inside(start, duration) => (1.0, 0.0, 0.0, 0.0),
        Shape::HalfSine { start, duration } if inside(start, duration) => {
            let w = std::f64::consts::PI / duration;
            let (s, c) = (w * (t - start)).sin_cos();
            (0.0, 0.0, c, s)
        }
        Shape::Haversine { start, duration } if inside(start, duration) => {
            let w = std::f64::consts::TAU / duration;
            let (s, c) = (w * (t - start)).sin_cos();
            (0.5, 0.0, 0.5 * s, -0.5 * c)
        }
        _ => (0.0, 0.0, 0.0, 0.0),
    }
}
