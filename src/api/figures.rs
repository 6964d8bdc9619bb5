//! The SVG figures of the answers that are series: time responses, mode
//! shapes, response PSDs (the sweeps and spectra draw their own), and the
//! identification's stabilisation diagrams, mode maps and MAC matrices.

use super::render::{self, Curve, Figure, Panel};

/// Named series of one panel.
pub type Series<'a> = Vec<(String, &'a [f64])>;

/// Points a curve keeps at most: long series are reduced to the smallest
/// and largest sample of each of `BUCKETS` stretches, so peaks survive.
const BUCKETS: usize = 2000;

/// (x, y) of a series, min–max decimated above 2 × [`BUCKETS`] points.
pub fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * BUCKETS {
        return x.iter().copied().zip(y.iter().copied()).collect();
    }
    let mut out = Vec::with_capacity(2 * BUCKETS);
    for b in 0..BUCKETS {
        let (lo, hi) = (
            b * n / BUCKETS,
            ((b + 1) * n / BUCKETS).max(b * n / BUCKETS + 1),
        );
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// A panel of named series against `x`.
pub fn panel(y_label: &str, x: &[f64], series: &[(String, &[f64])]) -> Panel {
    Panel {
        y_label: y_label.into(),
        curves: series
            .iter()
            .map(|(name, y)| Curve {
                name: name.clone(),
                points: points(x, y),
            })
            .collect(),
        markers: Vec::new(),
        log_y: false,
        ..Default::default()
    }
}

/// Stacked panels of time series, one per quantity: (label, series).
pub fn time_figure(title: String, time: &[f64], quantities: Vec<(&str, Series)>) -> Figure {
    Figure {
        title,
        x_label: "Time [s]".into(),
        log_x: false,
        panels: quantities
            .into_iter()
            .filter(|(_, s)| !s.is_empty())
            .map(|(label, s)| panel(label, time, &s))
            .collect(),
    }
}

/// The series that are present, with their names.
pub fn named<'a>(pairs: Vec<(&str, Option<&'a [f64]>)>) -> Series<'a> {
    pairs
        .into_iter()
        .filter_map(|(n, s)| s.map(|s| (n.to_string(), s)))
        .collect()
}

/// Each DOF's series of `per_dof[k]`, named `DOF {dofs[k]}`.
pub fn by_dof<'a>(dofs: &[usize], per_dof: &'a [Vec<f64>]) -> Series<'a> {
    dofs.iter()
        .zip(per_dof)
        .map(|(d, s)| (format!("DOF {d}"), s.as_slice()))
        .collect()
}

/// PSDs against frequency on log-log axes where they span decades.
pub fn psd_figure(title: String, frequency_hz: &[f64], panels: Vec<(&str, Series)>) -> Figure {
    Figure {
        title,
        x_label: "Frequency [Hz]".into(),
        log_x: render::wants_log(frequency_hz.iter().copied()),
        panels: panels
            .into_iter()
            .map(|(label, s)| {
                let mut p = panel(label, frequency_hz, &s);
                p.log_y = render::wants_log(s.iter().flat_map(|(_, y)| y.iter().copied()));
                p
            })
            .collect(),
    }
}

/// The stabilisation diagram: every pole at (natural frequency [Hz],
/// model order), in three dot series by its flags, and the modes chosen
/// marked above the highest order.
pub fn stabilisation(poles: &[crate::api::identify::frf::DiagramPoleOut], modes: &[f64]) -> Panel {
    let series =
        |name: &str, keep: &dyn Fn(&crate::api::identify::frf::DiagramPoleOut) -> bool| Curve {
            name: name.into(),
            points: poles
                .iter()
                .filter(|p| keep(p))
                .map(|p| (p.natural_frequency.hz, p.order as f64))
                .collect(),
        };
    let top = poles.iter().map(|p| p.order).max().unwrap_or(0) as f64 + 1.0;
    Panel {
        y_label: "Model order".into(),
        dots: vec![
            series("stable in frequency and damping", &|p| p.stable),
            series("stable in frequency", &|p| p.frequency_stable && !p.stable),
            series("new", &|p| !p.frequency_stable),
        ],
        markers: modes
            .iter()
            .enumerate()
            .map(|(k, &hz)| render::Marker {
                label: format!("mode {k}"),
                x: hz,
                y: top,
            })
            .collect(),
        ..Default::default()
    }
}

/// The modes at (natural frequency [Hz], damping ratio).
pub fn mode_map(modes: &[(f64, f64)]) -> Panel {
    Panel {
        y_label: "Damping ratio ζ".into(),
        dots: vec![Curve {
            name: "modes".into(),
            points: modes.to_vec(),
        }],
        ..Default::default()
    }
}

/// A MAC matrix, row i of `a` against column j of `b`, as shaded cells.
pub fn mac_cells(mac: &[Vec<f64>], rows: &str, columns: &str) -> Panel {
    Panel {
        y_label: rows.into(),
        cells: Some(render::Cells {
            values: mac.to_vec(),
            column_label: columns.into(),
        }),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_bucket_s_extremes() {
        let n = 1_000_003;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.001).sin()).collect();
        y[777_777] = 5.0;
        y[123_457] = -7.0;
        let p = points(&x, &y);
        assert!(p.len() <= 2 * BUCKETS);
        assert!(p.contains(&(777_777.0, 5.0)) && p.contains(&(123_457.0, -7.0)));
        assert!(p.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        let short = points(&x[..10], &y[..10]);
        assert_eq!(short.len(), 10);
    }
}
