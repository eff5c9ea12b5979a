// Right-hand side of the serial robot (seed 000 eq. 1/21) for a batch of states: one
// invocation evaluates f(x) for one state, with the model functions of common.wgsl. The
// parameters (layout IN in the prelude, written by Robot::gpu_params and
// src/models/robot/gpu.rs): a_i = K_i sqrt(p_ref) / Vref_i, b_i = K_{i+1} sqrt(p_ref) / Vref_i,
// the scaled coefficients c_{i,n} (row i), p_t, 1/sqrt(p_t) and u (the scaled input level).

@group(0) @binding(0) var<storage, read> params: array<REAL>;
@group(0) @binding(1) var<storage, read> states: array<REAL>;
@group(0) @binding(2) var<storage, read_write> out: array<REAL>;

const N: u32 = N_SEG;

fn prm(k: u32) -> REAL {
    return params[k];
}

// The model block: one record shared by every invocation here.
fn mdl(k: u32) -> REAL {
    return params[k];
}


@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= arrayLength(&states) / N) {
        return;
    }
    var q: array<REAL, N_SEG>;
    var up = params[IN_U];
    for (var i = 0u; i < N; i = i + 1u) {
        let p = pressure(i, states[k * N + i]);
        q[i] = phi(up - p);
        up = p;
    }
    for (var i = 0u; i < N; i = i + 1u) {
        var f = params[IN_A + i] * q[i];
        if (i + 1u < N) {
            f = f - params[IN_B + i] * q[i + 1u];
        }
        out[k * N + i] = f;
    }
}
