//! The centre of pressure of a C3D file's force plate (FORCE_PLATFORM parameters, type 2:
//! six analog channels Fx, Fy, Fz, Mx, My, Mz in the plate's own frame, the moments about
//! the transducer origin).
//!
//! **The plate's frame.** FORCE_PLATFORM:ORIGIN = (a, b, c) is the vector from the
//! transducer origin to the centre of the plate's working surface, in the plate's frame
//! (its z component negative for AMTI and Kistler plates, whose z axis points down: the
//! surface lies above the transducers; C3D User Guide, "FORCE_PLATFORM:ORIGIN", and the
//! manufacturers' notes). A force F applied at a point P = (pₓ, p_y, c) of the surface,
//! with a free moment about the vertical only, has the moment M = P × F + (0, 0, T_z)
//! about the transducer origin, so M_x = p_y F_z − c F_y and M_y = c F_x − pₓ F_z:
//!
//!   pₓ = (c Fₓ − M_y) / F_z,   p_y = (M_x + c F_y) / F_z
//!
//! (the same for the plate's reaction, F and M both negated), which for c = 0 is the
//! familiar (−M_y / F_z, M_x / F_z). Relative to the surface's centre the COP is
//! (pₓ − a, p_y − b).
//!
//! **Into the lab.** FORCE_PLATFORM:CORNERS gives the surface's corners in the lab frame,
//! numbered by the quadrants of the plate's x-y plane (+x+y, −x+y, −x−y, +x−y): the plate's
//! x axis in the lab is along corner 1 − corner 2, its y axis along corner 1 − corner 4, the
//! surface's centre the corners' mean. The COP in the lab is centre + (pₓ − a) eₓ +
//! (p_y − b) e_y, and the sway source takes its anterior coordinate (`--sagittal-axes`, as
//! for markers).
//!
//! **Units.** Forces in N; moments in N·mm or N·m by their ANALOG:UNITS (Nmm, N.mm, N·mm,
//! Nm, N.m, N·m); ORIGIN and CORNERS in POINT:UNITS (m, cm or mm). The COP is in metres.
//! Where |F_z| is below [`MIN_VERTICAL_FORCE_N`] no one stands on the plate and the COP is
//! not defined: refused, naming the sample.

use c3dio::{C3d, ForcePlatformType};

use super::C3dError;

/// Below this vertical force, N, the centre of pressure is not taken (no one on the plate;
/// the threshold Vicon's and Visual3D's processing use by default).
pub const MIN_VERTICAL_FORCE_N: f64 = 20.0;

/// The COP's lab coordinates, m, per analog sample, of force plate `plate` (1-based) of
/// `c3d`, with what the recording's layout says about it.
pub(super) struct PlateCop {
    /// (x, y, z) in the lab frame, m.
    pub points: Vec<[f64; 3]>,
    /// "force plate 1 (type 2, channels Fx1, ...)".
    pub description: String,
}

fn newton_metres_per(unit: &str) -> Option<f64> {
    let u: String = unit
        .trim()
        .to_ascii_lowercase()
        .chars()
        .filter(|c| !matches!(c, '.' | '·' | '*' | ' '))
        .collect();
    match u.as_str() {
        "nm" => Some(1.0),
        "nmm" => Some(0.001),
        _ => None,
    }
}

/// The centre of pressure of force plate `plate` (1-based) over the file's analog samples.
pub(super) fn plate_cop(c3d: &C3d, plate: usize, labels: &[String]) -> Result<PlateCop, C3dError> {
    let plates = &c3d.forces.force_platforms;
    let bad = |message: String| C3dError::Plate { plate, message };
    let Some(p) = plate.checked_sub(1).and_then(|i| plates.get(i)) else {
        return Err(bad(format!(
            "the file describes {} force plate{} (FORCE_PLATFORM:USED)",
            plates.len(),
            if plates.len() == 1 { "" } else { "s" }
        )));
    };
    if p.plate_type != ForcePlatformType::Type2 {
        return Err(bad(format!(
            "its FORCE_PLATFORM:TYPE is {:?}; the centre of pressure is computed for type 2 plates (Fx, Fy, Fz, Mx, My, Mz channels) only",
            p.plate_type
        )));
    }
    let length = super::recording::point_metres(c3d).ok_or_else(|| {
        bad(format!(
            "POINT:UNITS '{}' is not m, cm or mm, so ORIGIN and CORNERS have no length unit",
            c3d.points.units.iter().collect::<String>().escape_debug()
        ))
    })?;
    let mut columns = Vec::with_capacity(6);
    let mut names = Vec::with_capacity(6);
    for (k, quantity) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
        let number = p.channels[k] as usize;
        if number == 0 || number > labels.len() {
            return Err(bad(format!(
                "FORCE_PLATFORM:CHANNEL gives analog channel {number} for {quantity}, but the file has {} analog channels",
                labels.len()
            )));
        }
        let i = number - 1;
        let unit = super::recording::unit_of(c3d, i);
        let scale = if k < 3 {
            match unit.trim().to_ascii_lowercase().as_str() {
                "n" | "" => 1.0,
                _ => {
                    return Err(bad(format!(
                        "its {quantity} channel {} is in '{unit}' (ANALOG:UNITS), not N",
                        labels[i].trim()
                    )))
                }
            }
        } else {
            newton_metres_per(&unit).ok_or_else(|| {
                bad(format!(
                    "its {quantity} channel {} is in '{unit}' (ANALOG:UNITS), not N·mm or N·m",
                    labels[i].trim()
                ))
            })?
        };
        names.push(labels[i].trim().to_string());
        columns.push((i, scale));
    }
    let origin: [f64; 3] = std::array::from_fn(|k| p.origin[k] as f64 * length);
    let corners: [[f64; 3]; 4] =
        std::array::from_fn(|j| std::array::from_fn(|k| p.corners[j][k] as f64 * length));
    let unit = |v: [f64; 3]| -> Option<[f64; 3]> {
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        (n > 0.0 && n.is_finite()).then(|| v.map(|x| x / n))
    };
    let minus = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { std::array::from_fn(|k| a[k] - b[k]) };
    let (Some(ex), Some(ey)) = (
        unit(minus(corners[0], corners[1])),
        unit(minus(corners[0], corners[3])),
    ) else {
        return Err(bad(
            "FORCE_PLATFORM:CORNERS coincide: the plate's axes are not defined".into(),
        ));
    };
    let centre: [f64; 3] = std::array::from_fn(|k| corners.iter().map(|c| c[k]).sum::<f64>() / 4.0);
    let rows = c3d.analog.rows();
    let mut points = Vec::with_capacity(rows);
    for r in 0..rows {
        let [fx, fy, fz, mx, my, _] = std::array::from_fn(|k| {
            let (i, scale) = columns[k];
            c3d.analog.analog[r][i] * scale
        });
        // NaN fails the test too.
        if fz.abs().is_nan() || fz.abs() < MIN_VERTICAL_FORCE_N {
            return Err(bad(format!(
                "its vertical force {} is {fz} N at analog sample {r}, below {MIN_VERTICAL_FORCE_N} N: no one on the plate, no centre of pressure",
                names[2]
            )));
        }
        let c = origin[2];
        let px = (c * fx - my) / fz - origin[0];
        let py = (mx + c * fy) / fz - origin[1];
        points.push(std::array::from_fn(|k| centre[k] + px * ex[k] + py * ey[k]));
    }
    Ok(PlateCop {
        points,
        description: format!(
            "force plate {plate} (type 2; Fx, Fy, Fz, Mx, My, Mz: {})",
            names.join(", ")
        ),
    })
}
