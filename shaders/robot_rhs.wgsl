// Right-hand side of the serial robot (seed 000 eq. 1/21) for a batch of states: one
// invocation evaluates f(x) for one state (the integrator kernels share its model
// functions through robot_common.wgsl). Specialised by text substitution in src/backend/gpu.rs:
//   REAL = f32 | f64 (phi and pressure come from robot_common.wgsl), N_SEG = segments, ORDER = polynomial order, LAW = 0 sqrt | 1 piecewise |
//   2 smooth. Only + - * / sqrt are used (f64 transcendentals are unreliable on some drivers).
// Parameter layout (array<REAL>), written by Robot::gpu_params:
//   [0, N)            a_i = K_i sqrt(p_ref) / Vref_i
//   [N, 2N)           b_i = K_{i+1} sqrt(p_ref) / Vref_i
//   [2N, 2N+N*ORDER)  scaled coefficients c_{i,n} (row i, n = 0..ORDER-1)
//   then              p_t, 1/sqrt(p_t), u (scaled input level)

@group(0) @binding(0) var<storage, read> params: array<REAL>;
@group(0) @binding(1) var<storage, read> states: array<REAL>;
@group(0) @binding(2) var<storage, read_write> out: array<REAL>;

const N: u32 = N_SEGu;
const NC: u32 = ORDERu;
const P_PT: u32 = 2u * N + N * NC;

fn prm(k: u32) -> REAL {
    return params[k];
}


@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= arrayLength(&states) / N) {
        return;
    }
    var q: array<REAL, N_SEG>;
    var up = params[P_PT + 2u];
    for (var i = 0u; i < N; i = i + 1u) {
        let p = pressure(i, states[k * N + i]);
        q[i] = phi(up - p);
        up = p;
    }
    for (var i = 0u; i < N; i = i + 1u) {
        var f = params[i] * q[i];
        if (i + 1u < N) {
            f = f - params[N + i] * q[i + 1u];
        }
        out[k * N + i] = f;
    }
}
