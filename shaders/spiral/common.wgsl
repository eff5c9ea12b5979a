// Shared by the spiral kernels (shaders/spiral/impact.wgsl, static.wgsl; the kernel files
// are concatenated after the prelude): the record accessor, the Yeoh strip's stress, the
// probe of the driver's loop bound, the commit of a time slice and the bindings: the records,
// the outputs and the case states (each kernel's layouts REC, OUT, ST say what they hold).

@group(0) @binding(0) var<storage, read> rec: array<REAL>;
@group(0) @binding(1) var<storage, read_write> outv: array<REAL>;
@group(0) @binding(2) var<storage, read_write> st: array<REAL>;
// The cases still running (GpuContext::run_sliced): running[0] = their count, then their indices.
@group(0) @binding(3) var<storage, read> running: array<u32>;

// The case's record base.
var<private> rb: u32;

// Field f of this case's record.
fn rc(f: u32) -> REAL {
    return rec[rb + f];
}

// Nominal stress S and dS/dlambda at lambda = 1 + delta (section::stress).
struct St { s: REAL, ds: REAL };

fn stress(delta: REAL, c10: REAL, c20: REAL) -> St {
    let one = REAL(1.0);
    let two = REAL(2.0);
    let l = one + delta;
    let inv = one / l;
    let d = delta * (two + delta) * inv;
    let g = c10 + two * c20 * d * d;
    let a = delta * (REAL(4.0) + delta * (REAL(6.0) + delta * (REAL(4.0) + delta))) * inv * inv * inv;
    let da = one + REAL(3.0) * inv * inv * inv * inv;
    let dg = REAL(4.0) * c20 * d * (one + inv * inv);
    return St(two * a * g, two * (da * g + a * dg));
}

// Whether every loop of this invocation ran to its end: a driver that bounds the loop
// iterations of an invocation (lavapipe: 65,535 back-edges in all) ends each later loop after
// one pass once the bound is spent, so a loop of REC_PROBE (2) passes, a trip count the
// compiler cannot know, completes only if nothing before it was cut.
fn probe() -> bool {
    var n = 0u;
    let want = u32(rc(REC_PROBE));
    for (var i = 0u; i < want; i++) {
        n++;
    }
    return n == want;
}

// A case that one unit of work (a step, a root) cannot finish within the driver's loop bound.
const ST_CUT_SHORT: u32 = 5u;

// After a dispatch wrote slot `next` of the case's state at `sb`: commit it if no loop was
// cut (the case's status becomes `status`: negative while it runs), else halve the budget for
// the retry; false when a single unit does not fit (the case ends with ST_CUT_SHORT, which the
// caller also writes to its output).
fn commit(sb: u32, next: u32, budget: u32, status: REAL) -> bool {
    if (!probe()) {
        if (budget > 1u) {
            st[sb + ST_BUDGET] = REAL(budget / 2u);
            return true;
        }
        st[sb + ST_STATUS] = REAL(ST_CUT_SHORT);
        return false;
    }
    st[sb + ST_CUR] = REAL(next);
    st[sb + ST_STATUS] = status;
    return true;
}

// Whether invocation `i` has a case that is still running (its output, record and state all in
// the buffers, its status negative); sets `rb`, this case's record base.
fn running_case(i: u32) -> bool {
    if (i >= arrayLength(&outv) / OUT_STRIDE || (i + 1u) * REC_STRIDE > arrayLength(&rec) || (i + 1u) * ST_STRIDE > arrayLength(&st)) {
        return false;
    }
    rb = i * REC_STRIDE;
    return st[i * ST_STRIDE + ST_STATUS] < REAL(0.0);
}
