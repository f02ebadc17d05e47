//! Compare a backend's skinning with the reference on your own data (the skinning half of
//! [`crate::validate`]): positions and, where the skin has them, normals.
//!
//! The scale of vertex `i` is `max(1, |p|, |reference p'|)`; [`Report::max_scaled`] is the
//! largest `|fast − reference| / scale` over positions and normals, [`Report::max_rel`] the
//! largest difference relative to the reference result's length. `max_abs_exact` is NaN: there
//! is no f64 skinning path (the tests compute f64 per vertex themselves).
//!
//! ```
//! use dualquat::skinning::{demo, validate};
//! use dualquat::Backend;
//! let c = demo::cylinder(12, 16);
//! let skin = c.skin()?;
//! let pal = demo::cylinder_pose(150.0, 40.0);
//! let r = validate::skin_dqs(Backend::detect(), &skin, &dualquat::skinning::DqPalette::from_affines(&pal)?)?;
//! assert!(r.max_scaled <= 64.0 * f32::EPSILON, "{r}");
//! # Ok::<(), dualquat::Error>(())
//! ```

use super::{DqPalette, MatrixPalette, Skin};
use crate::batch::Points;
use crate::error::Error;
use crate::validate::{ulp_distance, Report};
use crate::{Backend, Engine};

/// One skinning call on an engine: positions out, optional normals out.
type SkinCall<'a> = &'a dyn Fn(&Engine, &mut Points, Option<&mut Points>) -> Result<(), Error>;

fn compare(backend: Backend, skin: &Skin, run: SkinCall<'_>) -> Result<Report, Error> {
    let n = skin.len();
    let e = Engine::new().serial();
    let (r, f) = (
        e.with_backend(Backend::Reference)?,
        e.with_backend(backend)?,
    );
    let has_n = skin.normals().is_some();
    let (mut pa, mut pb) = (Points::zeros(n), Points::zeros(n));
    let (mut na, mut nb) = (Points::zeros(n), Points::zeros(n));
    run(&f, &mut pa, has_n.then_some(&mut na))?;
    run(&r, &mut pb, has_n.then_some(&mut nb))?;
    let mut rep = Report {
        backend,
        len: n,
        components: n * if has_n { 6 } else { 3 },
        max_abs: 0.0,
        max_ulp: 0,
        worst_index: None,
        max_scaled: 0.0,
        max_rel: 0.0,
        // No f64 skinning path here: the tests compare with f64 per vertex themselves.
        max_abs_exact: f64::NAN,
    };
    let bind = skin.positions();
    for i in 0..n {
        let pr = pb.get(i).unwrap_or_default();
        let scale = 1f32
            .max(bind.get(i).unwrap_or_default().length())
            .max(pr.length());
        let mut pairs = vec![(pa.get(i), pb.get(i))];
        if has_n {
            pairs.push((na.get(i), nb.get(i)));
        }
        for (a, b) in pairs {
            let (a, b) = (a.unwrap_or_default(), b.unwrap_or_default());
            let size = b.length();
            for c in 0..3 {
                let (x, y) = (a[c], b[c]);
                let d = match (x.is_nan(), y.is_nan()) {
                    (true, true) => 0.0,
                    (false, false) => (x - y).abs(),
                    _ => f32::INFINITY,
                };
                rep.max_scaled = rep.max_scaled.max(d / scale);
                if size > 0.0 {
                    rep.max_rel = rep.max_rel.max(d / size);
                }
                if d > rep.max_abs {
                    rep.max_abs = d;
                    rep.worst_index = Some(i);
                }
                rep.max_ulp = rep.max_ulp.max(ulp_distance(x, y));
            }
        }
    }
    Ok(rep)
}

/// [`Engine::skin_lbs`] on `backend` against the reference.
pub fn skin_lbs(backend: Backend, skin: &Skin, palette: &MatrixPalette) -> Result<Report, Error> {
    compare(backend, skin, &|e, p, n| e.skin_lbs(skin, palette, p, n))
}

/// [`Engine::skin_dqs`] on `backend` against the reference.
pub fn skin_dqs(backend: Backend, skin: &Skin, palette: &DqPalette) -> Result<Report, Error> {
    compare(backend, skin, &|e, p, n| e.skin_dqs(skin, palette, p, n))
}
