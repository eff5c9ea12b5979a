// Double-f32 arithmetic: a value is the unevaluated sum hi + lo of two f32 (vec2: x = hi,
// y = lo), about 44 significand bits, for the few operations of an f32 kernel that need more
// than f32 (shaders/robot/diffs_wide.wgsl). The error-free transformations use only + - * and
// a bit mask: TwoSum (Knuth) for sums, and Dekker's product with each factor split by masking
// its 12 low significand bits, so that no product of the halves rounds and a fused
// multiply-add, which WGSL may or may not apply, cannot change a result.
//
// A shader compiler may simplify (a + b) - a to b, which turns TwoSum's error into 0: Mesa's
// lavapipe does (src/gpu/ds.rs measured 1,705 of 4,096 sums inexact). The sums are therefore
// multiplied by DS_ONE, 1.0 read from a buffer at run time (the kernel sets it), which no
// compiler can see through; luma.gl's fp64 shaders use the same device against the same
// simplification. lavapipe also rewrites chains of f32 additions where it sees fit
// (measured: p + (a + b) evaluated as (p + a) + b), and Dekker's product, whose error terms
// must be summed as written, came out inexact inside the robot's f32 kernel after an
// unrelated change to its caller (other results on 419 of 500 cases of tests/gpu_parity.rs,
// docs/PERFORMANCE.md, 2026-12-17) while src/gpu/ds.rs::check's small kernel stayed exact;
// with its products of halves passed through DS_ONE the results were those of before. So
// every product and partial sum whose order matters passes through DS_ONE. src/gpu/ds.rs::check
// runs these functions on the adapter before a kernel relies on them.

var<private> DS_ONE: f32;

// a + b = s + e exactly (Knuth's TwoSum).
fn two_sum(a: f32, b: f32) -> vec2<f32> {
    let s = (a + b) * DS_ONE;
    let bb = (s - a) * DS_ONE;
    return vec2<f32>(s, (a - (s - bb)) + (b - bb));
}

// s + e for |a| >= |b| (Dekker's FastTwoSum): the pair renormalised.
fn fast_two_sum(a: f32, b: f32) -> vec2<f32> {
    let s = (a + b) * DS_ONE;
    return vec2<f32>(s, b - (s - a));
}

// a = hi + lo with hi the 12 leading significand bits of a.
fn split(a: f32) -> vec2<f32> {
    let hi = bitcast<f32>(bitcast<u32>(a) & 0xfffff000u);
    return vec2<f32>(hi, a - hi);
}

// a b = p + e exactly (Dekker's product; every product of halves is exact).
fn two_prod(a: f32, b: f32) -> vec2<f32> {
    let p = a * b;
    let x = split(a);
    let y = split(b);
    let e = ((((x.x * y.x) * DS_ONE - p) + (x.x * y.y) * DS_ONE) + (x.y * y.x) * DS_ONE) + (x.y * y.y) * DS_ONE;
    return vec2<f32>(p, e);
}

fn ds_add(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let s = two_sum(a.x, b.x);
    return fast_two_sum(s.x, s.y + (a.y + b.y) * DS_ONE);
}

fn ds_mul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let p = two_prod(a.x, b.x);
    return fast_two_sum(p.x, p.y + (a.x * b.y + a.y * b.x) * DS_ONE);
}
