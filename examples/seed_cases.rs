//! Prints the worked values of the source document computed by the crate, in the source's
//! layout: section 1 (dual numbers d1 = dual(π/3, 2), d2 = dual(π/7, 5)) and section 5,
//! cases 1-4 (p, P = Q p Q* and R = dualquat_getRad(P), as w-first 4x2 and 4x1 columns).
//!
//! Run: `cargo run --example seed_cases`

use core::f64::consts::PI;
use dualquat::{DDualQuat, DDualVec3, Dual};
use glam::DVec3;

/// Rounds away the sign of values that print as zero (the source shows 1.776e-15 as such).
fn clean(x: f64) -> f64 {
    if x.abs() < 5e-4 {
        0.0
    } else {
        x
    }
}

fn dual(name: &str, d: Dual<f64>) {
    println!("{name:<18} = ({:>8.3}, {:>8.3})", d.real, d.dual);
}

/// A dual vector as the source's 4x2 dual-quaternion column pair (w, x, y, z).
fn matrix(v: DDualVec3) -> [[f64; 2]; 4] {
    [
        [0.0, 0.0],
        [v.real.x, v.dual.x],
        [v.real.y, v.dual.y],
        [v.real.z, v.dual.z],
    ]
}

fn main() {
    let d1 = Dual::new(PI / 3.0, 2.0);
    let d2 = Dual::new(PI / 7.0, 5.0);
    println!("Section 1: dual numbers, d1 = dual(π/3, 2), d2 = dual(π/7, 5)\n");
    dual("dual_add(d1, d2)", d1 + d2);
    dual("dual_mul(d1, d2)", d1 * d2);
    dual("dual_div(d1, d2)", d1 / d2);
    dual("dual_recip(d1)", d1.recip());
    dual("dual_power(d1, 3)", d1.powi(3));
    dual("dual_sqrt(d1)", d1.sqrt());
    dual("dual_sin(d1)", d1.sin());
    dual("dual_cos(d1)", d1.cos());
    dual("dual_tan(d1)", d1.tan());
    dual("dual_cot(d1)", d1.cot());

    println!("\nSection 5: Q = dualquat_spatial(t, n, d), P = Q p Q*, R = dualquat_getRad(P)\n");
    let cases = [
        ("Case 1 - null transformation", 0.0, DVec3::ZERO),
        (
            "Case 2 - rotation 45 degrees about the z axis",
            45.0,
            DVec3::ZERO,
        ),
        (
            "Case 3 - translation (1,2,1.5)",
            0.0,
            DVec3::new(1.0, 2.0, 1.5),
        ),
        (
            "Case 4 - translation (1,1,1) and 45 degrees rotation about z",
            45.0,
            DVec3::ONE,
        ),
    ];
    let p = DDualVec3::new(DVec3::new(10.0, 0.0, 0.0), DVec3::ZERO);
    for (title, deg, d) in cases {
        let q = DDualQuat::try_spatial(f64::to_radians(deg), DVec3::Z, d)
            .expect("the z axis is a valid rotation axis");
        let big_p = q.transform_dual_vec(p);
        let r = big_p.closest_point_to_origin();
        println!("{title}");
        println!(
            "  n = quat_vec(0, 0, 1)  t = {deg} deg  d = quat_vec({}, {}, {})",
            d.x, d.y, d.z
        );
        println!("  {:<17}  {:<19}  R", "p", "P");
        let (mp, mq) = (matrix(p), matrix(big_p));
        let rr = [0.0, r.x, r.y, r.z];
        for i in 0..4 {
            println!(
                "  ({:>7.3} {:>7.3})  ({:>8.3} {:>8.3})  ({:>7.3})",
                mp[i][0],
                mp[i][1],
                clean(mq[i][0]),
                clean(mq[i][1]),
                clean(rr[i])
            );
        }
        println!();
    }
}
