//! Maths in lanes: quaternions (glam order), the cross product, `sin_cos` and `atan2`.

use super::Lanes;

/// A quaternion in lanes, glam order.
#[derive(Clone, Copy)]
pub(crate) struct Q<L> {
    pub(crate) x: L,
    pub(crate) y: L,
    pub(crate) z: L,
    pub(crate) w: L,
}

impl<L: Lanes> Q<L> {
    #[inline(always)]
    pub(crate) fn from(a: &[L]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            z: a[2],
            w: a[3],
        }
    }

    /// Hamilton product `self * b`.
    #[inline(always)]
    pub(crate) fn mul(self, b: Self) -> Self {
        let a = self;
        Self {
            x: a.w
                .mul_add(b.x, a.x.mul_add(b.w, a.y.mul_sub(b.z, a.z.mul(b.y)))),
            y: a.w
                .mul_add(b.y, a.y.mul_add(b.w, a.z.mul_sub(b.x, a.x.mul(b.z)))),
            z: a.w
                .mul_add(b.z, a.z.mul_add(b.w, a.x.mul_sub(b.y, a.y.mul(b.x)))),
            w: a.w
                .mul_sub(b.w, a.x.mul_add(b.x, a.y.mul_add(b.y, a.z.mul(b.z)))),
        }
    }

    #[inline(always)]
    pub(crate) fn dot(self, b: Self) -> L {
        self.w.mul_add(
            b.w,
            self.z.mul_add(b.z, self.y.mul_add(b.y, self.x.mul(b.x))),
        )
    }

    #[inline(always)]
    pub(crate) fn scale(self, s: L) -> Self {
        Self {
            x: self.x.mul(s),
            y: self.y.mul(s),
            z: self.z.mul(s),
            w: self.w.mul(s),
        }
    }

    #[inline(always)]
    pub(crate) fn neg(self) -> Self {
        Self {
            x: self.x.neg(),
            y: self.y.neg(),
            z: self.z.neg(),
            w: self.w.neg(),
        }
    }

    /// `-self` in the lanes where `m` is set.
    #[inline(always)]
    pub(crate) fn neg_where(self, m: L::Mask) -> Self {
        let n = self.neg();
        Self {
            x: L::select(m, n.x, self.x),
            y: L::select(m, n.y, self.y),
            z: L::select(m, n.z, self.z),
            w: L::select(m, n.w, self.w),
        }
    }

    #[inline(always)]
    pub(crate) fn conj(self) -> Self {
        Self {
            x: self.x.neg(),
            y: self.y.neg(),
            z: self.z.neg(),
            w: self.w,
        }
    }

    #[inline(always)]
    pub(crate) fn out(self, o: &mut [L]) {
        o[0] = self.x;
        o[1] = self.y;
        o[2] = self.z;
        o[3] = self.w;
    }
}

/// A dual quaternion's 8 output lanes: the real part's columns, then the dual part's.
#[inline(always)]
pub(crate) fn dq_out<L: Lanes>(real: Q<L>, dual: Q<L>) -> [L; 8] {
    let mut o = [L::zero(); 8];
    real.out(&mut o[0..4]);
    dual.out(&mut o[4..8]);
    o
}

#[inline(always)]
pub(crate) fn cross<L: Lanes>(a: [L; 3], b: [L; 3]) -> [L; 3] {
    [
        a[1].mul_sub(b[2], a[2].mul(b[1])),
        a[2].mul_sub(b[0], a[0].mul(b[2])),
        a[0].mul_sub(b[1], a[1].mul(b[0])),
    ]
}

/// `sin` and `cos` of each lane: Cody-Waite reduction by π/2 (three-part constant) and the
/// Cephes `sinf` / `cosf` polynomials on [-π/4, π/4]; about 2 ULP for |x| up to a few thousand.
#[inline(always)]
pub(crate) fn sin_cos<L: Lanes>(x: L) -> (L, L) {
    let c = L::splat;
    let j = x.mul(c(core::f32::consts::FRAC_2_PI)).add(c(0.5)).floor();
    let r = j.neg_mul_add(c(1.570_312_5), x);
    let r = j.neg_mul_add(c(4.837_513e-4), r);
    let r = j.neg_mul_add(c(7.549_79e-8), r);
    let z = r.mul(r);
    let sp = z.mul_add(c(-1.951_529_6e-4), c(8.332_161e-3));
    let sp = z.mul_add(sp, c(-1.666_665_5e-1));
    let sr = r.mul(z).mul_add(sp, r);
    let cp = z.mul_add(c(2.443_315_7e-5), c(-1.388_731_6e-3));
    let cp = z.mul_add(cp, c(4.166_664_6e-2));
    let cr = z.mul(z).mul_add(cp, z.neg_mul_add(c(0.5), c(1.0)));
    // quadrant q = j mod 4, from floats only: swap sin/cos for odd q; sin < 0 for q = 2, 3;
    // cos < 0 for q = 1, 2.
    let q = j.sub(c(4.0).mul(j.mul(c(0.25)).floor()));
    let hi = q.mul(c(0.5)).floor();
    let odd = q.sub(hi.mul(c(2.0)));
    let q1 = q.add(c(1.0));
    let q1 = q1.sub(c(4.0).mul(q1.mul(c(0.25)).floor()));
    let hic = q1.mul(c(0.5)).floor();
    let swap = c(0.5).lt(odd);
    let sn = L::select(swap, cr, sr).mul(hi.neg_mul_add(c(2.0), c(1.0)));
    let cs = L::select(swap, sr, cr).mul(hic.neg_mul_add(c(2.0), c(1.0)));
    (sn, cs)
}

/// `atan2(y, x)` for `y, x >= 0` (the half angle of a rotation with `w >= 0`): reduced to
/// `[0, tan(π/8)]` with one division, then the Cephes `atanf` polynomial.
#[inline(always)]
pub(crate) fn atan2_pos<L: Lanes>(y: L, x: L) -> L {
    let c = L::splat;
    // atan2(y, x) = π/2 − atan(x / y) when y > x, so the ratio is in [0, 1].
    let swap = x.lt(y);
    let (num, den) = (L::select(swap, x, y), L::select(swap, y, x));
    // above tan(π/8): π/4 + atan((z − 1)/(z + 1)), with z = num / den
    let mid = c(0.414_213_57).mul(den).lt(num);
    let v = L::select(mid, num.sub(den), num).div(L::select(mid, num.add(den), den));
    let z = v.mul(v);
    let p = z.mul_add(c(8.053_744_5e-2), c(-1.387_768_5e-1));
    let p = z.mul_add(p, c(1.997_771_1e-1));
    let p = z.mul_add(p, c(-3.333_295e-1));
    let a = p
        .mul(z)
        .mul_add(v, v)
        .add(L::select(mid, c(core::f32::consts::FRAC_PI_4), L::zero()));
    L::select(swap, c(core::f32::consts::FRAC_PI_2).sub(a), a)
}
