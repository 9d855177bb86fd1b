//! The renderer's eight-pixel kernels for x86-64 CPUs with AVX2: each pixel
//! goes through the same IEEE operations, in the same order, as in the
//! portable code beside the scenes, so both draw the same bytes (tested on
//! the golden images and on random poses). Where a lane's numbers leave the
//! range the vector conversions share with the scalar ones (beyond ±2^30,
//! or not finite), its eight pixels are drawn by the portable code instead.

use super::car_scene::{neighbours, CarScene, Segment};
use super::uav_scene::{
    cone_pixels, gate_pixels, ground_pixels, ConeInView, PartInView, Pixels, CONE_HEIGHT_M, CONE_RADIUS_M, FOG_M as UAV_FOG_M, GROUND,
};
use super::{RayPlanes, HORIZON};
use nalgebra::{Matrix3, Vector3};
use std::arch::x86_64::*;

/// Eight pixels.
const W: usize = 8;

/// `[e(0), e(1), e(2)]` for an expression of the channel `c`, written out
/// (a closure would not always be inlined into the AVX2 function).
macro_rules! per_channel {
    ($c:ident => $e:expr) => {
        [
            {
                let $c = 0usize;
                $e
            },
            {
                let $c = 1usize;
                $e
            },
            {
                let $c = 2usize;
                $e
            },
        ]
    };
}

#[inline]
#[target_feature(enable = "avx2")]
fn splat(x: f32) -> __m256 {
    _mm256_set1_ps(x)
}

/// `floor_i32` on eight lanes whose values are within ±2^31 and not NaN.
#[inline]
#[target_feature(enable = "avx2")]
fn floor_i32(v: __m256) -> __m256i {
    let i = _mm256_cvttps_epi32(v);
    let above = _mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_cvtepi32_ps(i), v);
    // The comparison's lanes are -1 where truncation went up.
    _mm256_add_epi32(i, _mm256_castps_si256(above))
}

/// `f32::clamp(v, 0, 1)`, NaN kept.
#[inline]
#[target_feature(enable = "avx2")]
fn clamp01(v: __m256) -> __m256 {
    let v = _mm256_blendv_ps(v, splat(0.0), _mm256_cmp_ps::<_CMP_LT_OQ>(v, splat(0.0)));
    _mm256_blendv_ps(v, splat(1.0), _mm256_cmp_ps::<_CMP_GT_OQ>(v, splat(1.0)))
}

/// `v as u8` (saturating, NaN to 0), as i32 lanes.
#[inline]
#[target_feature(enable = "avx2")]
fn as_u8(v: __m256) -> __m256i {
    let v = _mm256_and_ps(v, _mm256_cmp_ps::<_CMP_ORD_Q>(v, v));
    _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(v, splat(0.0)), splat(255.0)))
}

/// `super::cell_noise` on eight cells.
#[inline]
#[target_feature(enable = "avx2")]
fn cell_noise(x: __m256i, y: __m256i) -> __m256 {
    let k = |c: u32| _mm256_set1_epi32(c as i32);
    let mut h = _mm256_xor_si256(_mm256_mullo_epi32(x, k(0x9E37_79B1)), _mm256_mullo_epi32(y, k(0x85EB_CA77)));
    h = _mm256_xor_si256(h, _mm256_srli_epi32::<15>(h));
    h = _mm256_mullo_epi32(h, k(0xC2B2_AE3D));
    h = _mm256_xor_si256(h, _mm256_srli_epi32::<13>(h));
    _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(h, k(0xFFFF))), splat(1.0 / 65536.0))
}

/// `super::haze` of colours given as float lanes, with weight `f`.
#[inline]
#[target_feature(enable = "avx2")]
fn haze(c: [__m256; 3], f: __m256) -> [__m256i; 3] {
    let f = clamp01(f);
    let keep = _mm256_sub_ps(splat(1.0), f);
    per_channel!(k => as_u8(_mm256_add_ps(_mm256_mul_ps(c[k], keep), _mm256_mul_ps(splat(HORIZON[k]), f))))
}

/// `super::sky` of eight rays' heights.
#[inline]
#[target_feature(enable = "avx2")]
fn sky(dz: __m256) -> [__m256i; 3] {
    let t = _mm256_sqrt_ps(clamp01(dz));
    let (a, b) = ([200.0, 222.0, 245.0], [80.0, 50.0, 10.0]);
    per_channel!(c => as_u8(_mm256_sub_ps(splat(a[c]), _mm256_mul_ps(splat(b[c]), t))))
}

/// `m * ray` for eight rays, summed as nalgebra sums it.
#[inline]
#[target_feature(enable = "avx2")]
fn rotate(m: &Matrix3<f32>, r: [__m256; 3]) -> [__m256; 3] {
    per_channel!(row => {
        let p = per_channel!(col => _mm256_mul_ps(splat(m[(row, col)]), r[col]));
        _mm256_add_ps(_mm256_add_ps(p[0], p[1]), p[2])
    })
}

/// The first eight floats of `v`.
#[inline]
#[target_feature(enable = "avx2")]
fn load1(v: &[f32]) -> __m256 {
    let v: &[f32; W] = v[..W].try_into().expect("eight lanes");
    // SAFETY: `v` is eight floats.
    unsafe { _mm256_loadu_ps(v.as_ptr()) }
}

/// Eight lanes of the three planes of a `RayPlanes` from `i` (a macro, so
/// that it is always inlined into the AVX2 function using it).
macro_rules! load {
    ($p:expr, $i:expr) => {{
        let (p, i) = ($p, $i);
        [load1(&p.x[i..]), load1(&p.y[i..]), load1(&p.z[i..])]
    }};
}

#[inline]
#[target_feature(enable = "avx2")]
fn store(v: __m256, out: &mut [f32]) {
    let out: &mut [f32; W] = (&mut out[..W]).try_into().expect("eight lanes");
    // SAFETY: `out` is eight floats.
    unsafe { _mm256_storeu_ps(out.as_mut_ptr(), v) }
}

/// Writes eight rgb8 pixels from their channels' lanes (0..=255 each).
#[inline]
#[target_feature(enable = "avx2")]
fn put_rgb(rgb: [__m256i; 3], out: &mut [u8]) {
    let out: &mut [u8; W * 3] = (&mut out[..W * 3]).try_into().expect("eight pixels");
    // Each lane's pixel in its low three bytes, then the lanes' bytes packed
    // twelve to each half.
    let px = _mm256_or_si256(rgb[0], _mm256_or_si256(_mm256_slli_epi32::<8>(rgb[1]), _mm256_slli_epi32::<16>(rgb[2])));
    let pack =
        _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
    let p = _mm256_shuffle_epi8(px, pack);
    let (lo, hi) = (_mm256_castsi256_si128(p), _mm256_extracti128_si256::<1>(p));
    let mut bytes = [0u8; 32];
    // SAFETY: `bytes` is thirty-two bytes.
    unsafe { _mm_storeu_si128(bytes.as_mut_ptr().cast(), lo) };
    // SAFETY: as above, from its twelfth byte.
    unsafe { _mm_storeu_si128(bytes[12..].as_mut_ptr().cast(), hi) };
    out.copy_from_slice(&bytes[..W * 3]);
}

/// Lanes where both `x` and `y` are finite and within ±2^30.
#[inline]
#[target_feature(enable = "avx2")]
fn in_range(x: __m256, y: __m256) -> __m256 {
    let abs = |v: __m256| _mm256_andnot_ps(splat(-0.0), v);
    _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(abs(x), splat(1073741824.0)), _mm256_cmp_ps::<_CMP_LT_OQ>(abs(y), splat(1073741824.0)))
}

/// The UAV's ground pass ([`super::uav_scene`]) on a band, eight pixels at a
/// time; the band's last few pixels and lanes out of range go through the
/// portable code.
#[target_feature(enable = "avx2")]
pub(super) fn uav_ground(m: &Matrix3<f32>, origin: &Vector3<f32>, rays: &RayPlanes, px: &mut Pixels) {
    let len = px.depth.len();
    let above = if origin.z > 0.0 { _mm256_castsi256_ps(_mm256_set1_epi32(-1)) } else { splat(0.0) };
    let (oz, ox, oy) = (splat(-origin.z), splat(origin.x), splat(origin.y));
    let mut k = 0;
    while k + W <= len {
        let d = rotate(m, load!(rays, px.start + k));
        store(d[0], &mut px.dirs.x[k..]);
        store(d[1], &mut px.dirs.y[k..]);
        store(d[2], &mut px.dirs.z[k..]);
        let ground = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(d[2], splat(-1e-4)), above);
        let t = _mm256_div_ps(oz, d[2]);
        let x = _mm256_add_ps(ox, _mm256_mul_ps(d[0], t));
        let y = _mm256_add_ps(oy, _mm256_mul_ps(d[1], t));
        if _mm256_movemask_ps(_mm256_andnot_ps(in_range(x, y), ground)) != 0 {
            ground_pixels(m, origin, rays, k..k + W, px);
            k += W;
            continue;
        }
        let quarter = splat(0.25);
        let checker = _mm256_and_si256(
            _mm256_add_epi32(floor_i32(_mm256_mul_ps(x, quarter)), floor_i32(_mm256_mul_ps(y, quarter))),
            _mm256_set1_epi32(1),
        );
        let first = _mm256_castsi256_ps(_mm256_cmpeq_epi32(checker, _mm256_setzero_si256()));
        let n = cell_noise(floor_i32(x), floor_i32(y));
        let colour: [__m256; 3] = per_channel!(c => {
            let base = _mm256_blendv_ps(splat(GROUND[1][c] as f32), splat(GROUND[0][c] as f32), first);
            let grain = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(_mm256_mul_ps(splat([8.0, 10.0, 6.0][c]), n)));
            _mm256_add_ps(base, grain)
        });
        let g = haze(colour, _mm256_div_ps(t, splat(UAV_FOG_M)));
        let s = sky(d[2]);
        let ground_i = _mm256_castps_si256(ground);
        put_rgb(per_channel!(c => _mm256_blendv_epi8(s[c], g[c], ground_i)), &mut px.band[k * 3..]);
        store(_mm256_blendv_ps(splat(f32::INFINITY), t, ground), &mut px.depth[k..]);
        k += W;
    }
    ground_pixels(m, origin, rays, k..len, px);
}

/// Draws the lanes of `hit` (a mask) of eight pixels from band pixel `k`:
/// colours `rgb` (0..=255) hazed for depths `t`, which become their depths.
#[inline]
#[target_feature(enable = "avx2")]
fn draw_lanes(px: &mut Pixels, k: usize, hit: __m256, t: __m256, rgb: [__m256; 3]) {
    let mask = _mm256_movemask_ps(hit);
    if mask == 0 {
        return;
    }
    let mut colours = [0u8; W * 3];
    put_rgb(haze(rgb, _mm256_div_ps(t, splat(UAV_FOG_M))), &mut colours);
    store(_mm256_blendv_ps(load1(&px.depth[k..]), t, hit), &mut px.depth[k..]);
    for lane in 0..W {
        if mask & (1 << lane) != 0 {
            px.band[(k + lane) * 3..(k + lane) * 3 + 3].copy_from_slice(&colours[lane * 3..lane * 3 + 3]);
        }
    }
}

/// The columns `u..u + 8` as lanes.
#[inline]
#[target_feature(enable = "avx2")]
fn columns(u: usize) -> __m256i {
    _mm256_add_epi32(_mm256_set1_epi32(u as i32), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))
}

/// `uav_scene::gate_row` eight pixels at a time: each lane tests the parts
/// in order as `gate_pixels` does, and keeps the nearest hit's colour.
#[target_feature(enable = "avx2")]
pub(super) fn gate_row(m: &Matrix3<f32>, parts: &[PartInView], v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    let mut u = us.start;
    while u + W <= us.end {
        let k = v * px.w + u - px.start;
        let lanes_u = columns(u);
        let mut depth = load1(&px.depth[k..]);
        let mut drawn = splat(0.0);
        let mut colour = [splat(0.0); 3];
        let d = rotate(m, load!(&*px.dirs, k));
        let inv = per_channel!(a => _mm256_div_ps(splat(1.0), d[a]));
        let abs = |x: __m256| _mm256_andnot_ps(splat(-0.0), x);
        for p in parts {
            let r = p.rect;
            if v < r.1 || v >= r.3 {
                continue;
            }
            let inside = _mm256_andnot_si256(
                _mm256_cmpgt_epi32(_mm256_set1_epi32(r.0 as i32), lanes_u),
                _mm256_cmpgt_epi32(_mm256_set1_epi32(r.2 as i32), lanes_u),
            );
            let active = _mm256_and_ps(_mm256_castsi256_ps(inside), _mm256_cmp_ps::<_CMP_GT_OQ>(depth, splat(p.hidden)));
            if _mm256_movemask_ps(active) == 0 {
                continue;
            }
            let (mut t_near, mut t_far, mut axis, mut outside) =
                (splat(f32::NEG_INFINITY), splat(f32::INFINITY), _mm256_setzero_si256(), splat(0.0));
            for a in 0..3 {
                let (o, h) = (p.origin[a], p.part.half[a]);
                let parallel = _mm256_cmp_ps::<_CMP_LT_OQ>(abs(d[a]), splat(1e-9));
                if o.abs() > h {
                    outside = _mm256_or_ps(outside, parallel);
                }
                let (t0, t1) = (_mm256_mul_ps(splat(-h - o), inv[a]), _mm256_mul_ps(splat(h - o), inv[a]));
                let swap = _mm256_cmp_ps::<_CMP_GT_OQ>(t0, t1);
                let (t0, t1) = (_mm256_blendv_ps(t0, t1, swap), _mm256_blendv_ps(t1, t0, swap));
                let nearer = _mm256_andnot_ps(parallel, _mm256_cmp_ps::<_CMP_GT_OQ>(t0, t_near));
                t_near = _mm256_blendv_ps(t_near, t0, nearer);
                axis = _mm256_blendv_epi8(axis, _mm256_set1_epi32(a as i32), _mm256_castps_si256(nearer));
                t_far = _mm256_blendv_ps(_mm256_min_ps(t1, t_far), t_far, parallel);
            }
            let hit = _mm256_and_ps(
                _mm256_andnot_ps(outside, active),
                _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_LE_OQ>(t_near, t_far),
                    _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(t_near, splat(0.0)), _mm256_cmp_ps::<_CMP_LT_OQ>(t_near, depth)),
                ),
            );
            if _mm256_movemask_ps(hit) == 0 {
                continue;
            }
            // The lit colour of the face hit: entry `2 axis + (the ray's
            // component along the axis is not negative)` of six.
            let along = _mm256_blendv_ps(
                _mm256_blendv_ps(d[0], d[1], _mm256_castsi256_ps(_mm256_cmpeq_epi32(axis, _mm256_set1_epi32(1)))),
                d[2],
                _mm256_castsi256_ps(_mm256_cmpeq_epi32(axis, _mm256_set1_epi32(2))),
            );
            let not_negative = _mm256_andnot_si256(_mm256_srai_epi32::<31>(_mm256_castps_si256(along)), _mm256_set1_epi32(1));
            let index = _mm256_add_epi32(_mm256_add_epi32(axis, axis), not_negative);
            let lit = &p.part.lit;
            for (c, channel) in colour.iter_mut().enumerate() {
                let table = _mm256_setr_epi32(
                    lit[0][0][c] as i32,
                    lit[0][1][c] as i32,
                    lit[1][0][c] as i32,
                    lit[1][1][c] as i32,
                    lit[2][0][c] as i32,
                    lit[2][1][c] as i32,
                    0,
                    0,
                );
                *channel = _mm256_blendv_ps(*channel, _mm256_cvtepi32_ps(_mm256_permutevar8x32_epi32(table, index)), hit);
            }
            depth = _mm256_blendv_ps(depth, t_near, hit);
            drawn = _mm256_or_ps(drawn, hit);
        }
        draw_lanes(px, k, drawn, depth, colour);
        u += W;
    }
    gate_pixels(m, parts, v, u..us.end, px);
}

/// `uav_scene::cone_row` eight pixels at a time.
#[target_feature(enable = "avx2")]
pub(super) fn cone_row(cone: &ConeInView, v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    let o = cone.origin;
    // `uav_scene::ray_cone`'s terms that do not depend on the ray.
    let k_ = CONE_RADIUS_M / CONE_HEIGHT_M;
    let k2 = k_ * k_;
    let oz = CONE_HEIGHT_M - o.z;
    let c = o.x * o.x + o.y * o.y - k2 * oz * oz;
    let (stripe_lo, stripe_hi) = (0.45 * CONE_HEIGHT_M, 0.65 * CONE_HEIGHT_M);
    let mut u = us.start;
    while u + W <= us.end {
        let k = v * px.w + u - px.start;
        let depth = load1(&px.depth[k..]);
        let visible = _mm256_cmp_ps::<_CMP_GT_OQ>(depth, splat(cone.hidden));
        if _mm256_movemask_ps(visible) == 0 {
            u += W;
            continue;
        }
        let d = load!(&*px.dirs, k);
        let mul = _mm256_mul_ps;
        let a = _mm256_sub_ps(_mm256_add_ps(mul(d[0], d[0]), mul(d[1], d[1])), mul(mul(splat(k2), d[2]), d[2]));
        let b = mul(splat(2.0), _mm256_add_ps(_mm256_add_ps(mul(splat(o.x), d[0]), mul(splat(o.y), d[1])), mul(splat(k2 * oz), d[2])));
        let disc = _mm256_sub_ps(mul(b, b), mul(mul(splat(4.0), a), splat(c)));
        let abs_a = _mm256_andnot_ps(splat(-0.0), a);
        let solvable = _mm256_andnot_ps(
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(disc, splat(0.0)), _mm256_cmp_ps::<_CMP_LT_OQ>(abs_a, splat(1e-9))),
            visible,
        );
        if _mm256_movemask_ps(solvable) == 0 {
            u += W;
            continue;
        }
        let sq = _mm256_sqrt_ps(disc);
        // -b is a sign flip, as `-b` is in the scalar code.
        let (minus_b, two_a) = (_mm256_xor_ps(b, splat(-0.0)), mul(splat(2.0), a));
        let t1 = _mm256_div_ps(_mm256_sub_ps(minus_b, sq), two_a);
        let t2 = _mm256_div_ps(_mm256_add_ps(minus_b, sq), two_a);
        let swap = _mm256_cmp_ps::<_CMP_LT_OQ>(t2, t1);
        let (lo, hi) = (_mm256_blendv_ps(t1, t2, swap), _mm256_blendv_ps(t2, t1, swap));
        let on_cone = |t: __m256| {
            let z = _mm256_add_ps(splat(o.z), mul(d[2], t));
            let ok = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(t, splat(0.0)),
                _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(z, splat(0.0)), _mm256_cmp_ps::<_CMP_LE_OQ>(z, splat(CONE_HEIGHT_M))),
            );
            (ok, z)
        };
        let ((first, z_lo), (second, z_hi)) = (on_cone(lo), on_cone(hi));
        let t = _mm256_blendv_ps(hi, lo, first);
        let z = _mm256_blendv_ps(z_hi, z_lo, first);
        let hit = _mm256_and_ps(_mm256_and_ps(solvable, _mm256_or_ps(first, second)), _mm256_cmp_ps::<_CMP_LT_OQ>(t, depth));
        let stripe = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(z, splat(stripe_lo)), _mm256_cmp_ps::<_CMP_LT_OQ>(z, splat(stripe_hi)));
        let rgb = per_channel!(c => _mm256_blendv_ps(splat(cone.body[c] as f32), splat(cone.stripe[c] as f32), stripe));
        draw_lanes(px, k, hit, t, rgb);
        u += W;
    }
    cone_pixels(cone, v, u..us.end, px);
}

#[inline]
#[target_feature(enable = "avx2")]
fn lanes_u32(v: __m256i) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: `out` is eight u32s.
    unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), v) };
    out
}

#[inline]
#[target_feature(enable = "avx2")]
fn lanes(v: __m256) -> [f32; W] {
    let mut out = [0f32; W];
    store(v, &mut out);
    out
}

/// `yes` in the lanes of `mask`, `no` in the others.
#[inline]
#[target_feature(enable = "avx2")]
fn select(mask: __m256, yes: __m256, no: __m256) -> __m256 {
    _mm256_blendv_ps(no, yes, mask)
}

/// The fields of each lane's segment (`car_scene::Segment`), as eight
/// planes: ax, ay, abx, aby, len2, len, s0 and padding. Eight loads and a
/// transpose, which on these CPUs costs less than a gather per field.
#[inline]
#[target_feature(enable = "avx2")]
fn segment_fields(segments: &[Segment], i: [u32; W]) -> [__m256; 8] {
    let mut r = [splat(0.0); W];
    for (r, i) in r.iter_mut().zip(i) {
        let segment: *const Segment = &segments[i as usize];
        // SAFETY: a segment is eight floats (`repr(C)`, its size asserted).
        *r = unsafe { _mm256_loadu_ps(segment.cast()) };
    }
    // The classic 8x8 transpose: pairs, then quads, then halves.
    let (t0, t1, t2, t3) =
        (_mm256_unpacklo_ps(r[0], r[1]), _mm256_unpackhi_ps(r[0], r[1]), _mm256_unpacklo_ps(r[2], r[3]), _mm256_unpackhi_ps(r[2], r[3]));
    let (t4, t5, t6, t7) =
        (_mm256_unpacklo_ps(r[4], r[5]), _mm256_unpackhi_ps(r[4], r[5]), _mm256_unpacklo_ps(r[6], r[7]), _mm256_unpackhi_ps(r[6], r[7]));
    let (q0, q1) = (_mm256_shuffle_ps::<0x44>(t0, t2), _mm256_shuffle_ps::<0xEE>(t0, t2));
    let (q2, q3) = (_mm256_shuffle_ps::<0x44>(t1, t3), _mm256_shuffle_ps::<0xEE>(t1, t3));
    let (q4, q5) = (_mm256_shuffle_ps::<0x44>(t4, t6), _mm256_shuffle_ps::<0xEE>(t4, t6));
    let (q6, q7) = (_mm256_shuffle_ps::<0x44>(t5, t7), _mm256_shuffle_ps::<0xEE>(t5, t7));
    [
        _mm256_permute2f128_ps::<0x20>(q0, q4),
        _mm256_permute2f128_ps::<0x20>(q1, q5),
        _mm256_permute2f128_ps::<0x20>(q2, q6),
        _mm256_permute2f128_ps::<0x20>(q3, q7),
        _mm256_permute2f128_ps::<0x31>(q0, q4),
        _mm256_permute2f128_ps::<0x31>(q1, q5),
        _mm256_permute2f128_ps::<0x31>(q2, q6),
        _mm256_permute2f128_ps::<0x31>(q3, q7),
    ]
}

/// `road_coords`' projection of the points (x, y) on segments with fields
/// `f` ([`segment_fields`]): (t, squared distance), as
/// `ClosedPath::project_on_segment` computes them.
#[inline]
#[target_feature(enable = "avx2")]
fn project(f: &[__m256; 8], x: __m256, y: __m256) -> (__m256, __m256) {
    let (ax, ay, abx, aby, len2) = (f[0], f[1], f[2], f[3], f[4]);
    let (apx, apy) = (_mm256_sub_ps(x, ax), _mm256_sub_ps(y, ay));
    let along = _mm256_div_ps(_mm256_add_ps(_mm256_mul_ps(apx, abx), _mm256_mul_ps(apy, aby)), len2);
    let t = select(_mm256_cmp_ps::<_CMP_GT_OQ>(len2, splat(0.0)), clamp01(along), splat(0.0));
    let (ex, ey) = (_mm256_sub_ps(apx, _mm256_mul_ps(abx, t)), _mm256_sub_ps(apy, _mm256_mul_ps(aby, t)));
    (t, _mm256_add_ps(_mm256_mul_ps(ex, ex), _mm256_mul_ps(ey, ey)))
}

/// The car's frame after a turn about the vertical
/// (`CarScene::turned_pixels`), eight pixels at a time: the grid lookup,
/// the three segments' projections and the colour rules lane by lane; the
/// dashes' and kerbs' `rem_euclid` per lane where a lane needs one.
#[target_feature(enable = "avx2")]
pub(super) fn car_ground(scene: &CarScene, m: &Matrix3<f32>, origin: &Vector3<f32>, start: usize, band: &mut [u8]) {
    let len = band.len() / 3;
    let (view, g) = (&scene.view, &scene.segments);
    let n = g.len() as u32;
    let half = scene.half_width;
    let mut k = 0;
    while k + W <= len {
        let i = start + k;
        let t = load1(&view.t[i..]);
        let ground = _mm256_cmp_ps::<_CMP_ORD_Q>(t, t);
        if _mm256_movemask_ps(ground) == 0 {
            for (px, sky) in band[k * 3..(k + W) * 3].chunks_exact_mut(3).zip(&view.sky[i..i + W]) {
                px.copy_from_slice(sky);
            }
            k += W;
            continue;
        }
        let d = rotate(m, load!(&scene.planes, i));
        let x = _mm256_add_ps(splat(origin.x), _mm256_mul_ps(d[0], t));
        let y = _mm256_add_ps(splat(origin.y), _mm256_mul_ps(d[1], t));
        if _mm256_movemask_ps(_mm256_andnot_ps(in_range(x, y), ground)) != 0 {
            scene.turned_pixels(m, origin, start, k..k + W, band);
            k += W;
            continue;
        }
        // road_coords: the cell, its segment and its two neighbours.
        let ci = floor_i32(_mm256_div_ps(_mm256_sub_ps(x, splat(scene.origin[0])), splat(super::car_scene::CELL_M)));
        let cj = floor_i32(_mm256_div_ps(_mm256_sub_ps(y, splat(scene.origin[1])), splat(super::car_scene::CELL_M)));
        let minus_one = _mm256_set1_epi32(-1);
        let in_grid = _mm256_and_si256(
            _mm256_and_si256(_mm256_cmpgt_epi32(ci, minus_one), _mm256_cmpgt_epi32(cj, minus_one)),
            _mm256_and_si256(
                _mm256_cmpgt_epi32(_mm256_set1_epi32(scene.cols as i32), ci),
                _mm256_cmpgt_epi32(_mm256_set1_epi32(scene.rows as i32), cj),
            ),
        );
        let in_grid = _mm256_and_si256(in_grid, _mm256_castps_si256(ground));
        let cell = _mm256_and_si256(_mm256_add_epi32(_mm256_mullo_epi32(cj, _mm256_set1_epi32(scene.cols as i32)), ci), in_grid);
        // Each lane's segment and its two neighbours (0 for a lane off the road).
        let (cells, inside) = (lanes_u32(cell), lanes_u32(in_grid));
        let mut segs = [[0u32; W]; 3];
        let mut near = [0i32; W];
        for lane in 0..W {
            let seg = if inside[lane] != 0 { scene.nearest[cells[lane] as usize] } else { super::car_scene::NONE };
            if seg != super::car_scene::NONE {
                near[lane] = -1;
                (segs[0][lane], segs[2][lane]) = neighbours(seg, n);
                segs[1][lane] = seg;
            }
        }
        // SAFETY: `near` is eight i32s.
        let near = _mm256_castsi256_ps(unsafe { _mm256_loadu_si256(near.as_ptr().cast()) });
        let fields = [segment_fields(g, segs[0]), segment_fields(g, segs[1]), segment_fields(g, segs[2])];
        let ((t0, d0), (t1, d1), (t2, d2)) = (project(&fields[0], x, y), project(&fields[1], x, y), project(&fields[2], x, y));
        // The first strictly nearest, as `road_coords` picks it (a lane whose
        // first distance is not finite starts from segment 0).
        let first = _mm256_cmp_ps::<_CMP_LT_OQ>(d0, splat(f32::INFINITY));
        let zero_fields = segment_fields(g, [0; W]);
        let (bt, bd) = (select(first, t0, splat(0.0)), select(first, d0, splat(f32::INFINITY)));
        let second = _mm256_cmp_ps::<_CMP_LT_OQ>(d1, bd);
        let (bt, bd) = (select(second, t1, bt), select(second, d1, bd));
        let third = _mm256_cmp_ps::<_CMP_LT_OQ>(d2, bd);
        let bt = select(third, t2, bt);
        let mut best = zero_fields;
        for (f, b) in best.iter_mut().enumerate() {
            *b = select(third, fields[2][f], select(second, fields[1][f], select(first, fields[0][f], *b)));
        }
        let (ax, ay, abx, aby, seg_len, s0) = (best[0], best[1], best[2], best[3], best[5], best[6]);
        let rx = _mm256_sub_ps(x, _mm256_add_ps(ax, _mm256_mul_ps(abx, bt)));
        let ry = _mm256_sub_ps(y, _mm256_add_ps(ay, _mm256_mul_ps(aby, bt)));
        let lateral = _mm256_div_ps(_mm256_sub_ps(_mm256_mul_ps(abx, ry), _mm256_mul_ps(aby, rx)), seg_len);
        let s = _mm256_add_ps(s0, _mm256_mul_ps(bt, seg_len));
        // ground_colour's rules.
        let a = _mm256_andnot_ps(splat(-0.0), lateral);
        let le = |v: __m256, c: f32| _mm256_cmp_ps::<_CMP_LE_OQ>(v, splat(c));
        let ge = |v: __m256, c: f32| _mm256_cmp_ps::<_CMP_GE_OQ>(v, splat(c));
        let road = _mm256_and_ps(near, le(a, half));
        let line = _mm256_and_ps(road, _mm256_and_ps(ge(a, half - 0.45), le(a, half - 0.2)));
        let centre = _mm256_andnot_ps(line, _mm256_and_ps(road, le(a, 0.12)));
        let kerb = _mm256_andnot_ps(road, _mm256_and_ps(near, le(a, half + 0.8)));
        // The dashes and the kerbs' stripes: `rem_euclid` lane by lane.
        let (centre_m, kerb_m) = (_mm256_movemask_ps(centre), _mm256_movemask_ps(kerb));
        let (mut dash, mut red) = ([0i32; W], [0i32; W]);
        if centre_m | kerb_m != 0 {
            let s = lanes(s);
            for lane in 0..W {
                if centre_m & (1 << lane) != 0 && s[lane].rem_euclid(9.0) < 4.5 {
                    dash[lane] = -1;
                }
                if kerb_m & (1 << lane) != 0 && s[lane].rem_euclid(2.0) < 1.0 {
                    red[lane] = -1;
                }
            }
        }
        // SAFETY: both are eight i32s.
        let (dash, red) = unsafe { (_mm256_loadu_si256(dash.as_ptr().cast()), _mm256_loadu_si256(red.as_ptr().cast())) };
        let (dash, red) = (_mm256_castsi256_ps(dash), _mm256_castsi256_ps(red));
        let asphalt = _mm256_andnot_ps(_mm256_or_ps(line, dash), road);
        let grain = _mm256_cvttps_epi32(_mm256_mul_ps(
            cell_noise(_mm256_cvttps_epi32(_mm256_mul_ps(x, splat(3.0))), _mm256_cvttps_epi32(_mm256_mul_ps(y, splat(3.0)))),
            splat(14.0),
        ));
        let grain = _mm256_cvtepi32_ps(grain);
        let grass_n = cell_noise(floor_i32(x), floor_i32(y));
        let fine = cell_noise(
            _mm256_add_epi32(_mm256_cvttps_epi32(_mm256_mul_ps(x, splat(4.0))), _mm256_set1_epi32(7)),
            _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_mul_ps(y, splat(4.0))), _mm256_set1_epi32(3)),
        );
        let grass = [
            as_u8(_mm256_add_ps(splat(52.0), _mm256_mul_ps(splat(18.0), grass_n))),
            as_u8(_mm256_add_ps(_mm256_add_ps(splat(118.0), _mm256_mul_ps(splat(30.0), grass_n)), _mm256_mul_ps(splat(10.0), fine))),
            as_u8(_mm256_add_ps(splat(44.0), _mm256_mul_ps(splat(10.0), fine))),
        ];
        let colour: [__m256; 3] = per_channel!(c => {
            let mut v = _mm256_cvtepi32_ps(grass[c]);
            v = select(kerb, select(red, splat([200.0, 30.0, 30.0][c]), splat(240.0)), v);
            v = select(asphalt, _mm256_add_ps(splat([84.0, 86.0, 90.0][c]), grain), v);
            v = select(_mm256_andnot_ps(line, dash), splat([235.0, 205.0, 50.0][c]), v);
            select(line, splat(235.0), v)
        });
        // The haze of each pixel's distance, as `Haze::apply` blends it.
        let keep = load1(&view.keep[i..]);
        let rgb: [__m256i; 3] = per_channel!(c => as_u8(_mm256_add_ps(_mm256_mul_ps(colour[c], keep), load1(&view.add[c][i..]))));
        put_rgb(rgb, &mut band[k * 3..]);
        // The sky's lanes from the view.
        let sky_m = _mm256_movemask_ps(ground) ^ 0xFF;
        for lane in 0..W {
            if sky_m & (1 << lane) != 0 {
                band[(k + lane) * 3..(k + lane) * 3 + 3].copy_from_slice(&view.sky[i + lane]);
            }
        }
        k += W;
    }
    scene.turned_pixels(m, origin, start, k..len, band);
}
