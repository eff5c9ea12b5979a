//! GPU adapters and the wgpu context (created once, reused): adapter discovery (`softsweep
//! devices`), one pipeline, dispatch and readback path, faults and device loss as
//! [`GpuError`]s, and the kernels with the layouts they own: the robot right-hand side
//! (shaders/robot_rhs.wgsl), whole robot cases with RK4 (shaders/robot_rk4.wgsl) and RODAS4
//! (shaders/robot_adaptive.wgsl), time-sliced, and the FREE geometry (shaders/free.wgsl, uniform
//! block [`FreeUniform`]). Every kernel is specialised to its batch by text substitution and
//! checked against the CPU reference in tests/gpu.rs, tests/gpu_parity.rs and tests/free.rs.

/// What an adapter offers, as `softsweep devices` reports it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AdapterReport {
    /// Adapter name (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    pub name: String,
    /// Device type (DiscreteGpu, Cpu, ...).
    pub device_type: String,
    /// Graphics backend (Vulkan, Metal, ...).
    pub backend: String,
    /// Driver name and info.
    pub driver: String,
    /// Whether WGSL f64 is available (SHADER_F64).
    pub shader_f64: bool,
    /// Largest storage buffer binding in bytes.
    pub max_storage_binding: u64,
    /// Largest buffer in bytes.
    pub max_buffer: u64,
    /// Workgroups per dispatch dimension.
    pub max_workgroups_per_dim: u32,
    /// Invocations per workgroup.
    pub max_invocations_per_workgroup: u32,
}

/// Enumerate the adapters wgpu finds on the primary backends (Vulkan, Metal, DX12, browser
/// WebGPU), or on those `WGPU_BACKEND` names.
pub fn list_adapters() -> Vec<AdapterReport> {
    let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters
        .iter()
        .map(|a| {
            let info = a.get_info();
            let l = a.limits();
            AdapterReport {
                name: info.name.clone(),
                device_type: format!("{:?}", info.device_type),
                backend: format!("{:?}", info.backend),
                driver: format!("{} {}", info.driver, info.driver_info).trim().to_string(),
                shader_f64: a.features().contains(wgpu::Features::SHADER_F64),
                max_storage_binding: l.max_storage_buffer_binding_size as u64,
                max_buffer: l.max_buffer_size,
                max_workgroups_per_dim: l.max_compute_workgroups_per_dimension,
                max_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            }
        })
        .collect()
}

/// Steps per case and dispatch of the time-sliced integrator kernels: small enough for
/// lavapipe's loop bound (~5,900 RK4 steps per invocation) and for desktop watchdogs.
pub const STEP_BUDGET: u32 = 2048;

/// Step attempts per case and dispatch of the RODAS4 kernel (each attempt is 6 stages).
pub const RODAS_BUDGET: u32 = 512;

/// The stage code of a Rosenbrock step for shaders/robot_adaptive.wgsl, generated from the
/// tableau (KPP form, as method::rosenbrock::stage_solve evaluates it, term by term in the same
/// order): inputs y, f0, ft, lu, h, inv_h, t; outputs y1 and the error estimate er.
fn rodas_stages(tab: &crate::method::tableau::RosenbrockTableau, lit: &dyn Fn(f64) -> String) -> String {
    let mut s = String::new();
    let ind = "            ";
    for st in 0..tab.stages {
        s += &format!("{ind}var k{st}: array<REAL, N_SEG>;\n");
    }
    for st in 0..tab.stages {
        if st == 0 || !tab.new_f[st] {
            if st == 0 {
                s += &format!("{ind}fs = f0;\n");
            }
        } else {
            s += &format!("{ind}yt = y;\n");
            for (j, &a) in tab.a[st].iter().enumerate() {
                if a != 0.0 {
                    s += &format!("{ind}for (var i = 0u; i < N; i = i + 1u) {{ yt[i] = yt[i] + REAL({}) * k{j}[i]; }}\n", lit(a));
                }
            }
            s += &format!("{ind}fs = rhs(t + REAL({}) * h, yt);\n", lit(tab.alpha[st]));
        }
        s += &format!("{ind}bb = fs;\n");
        for (j, &c) in tab.c[st].iter().enumerate() {
            if c != 0.0 {
                s += &format!("{ind}{{ let cc = REAL({}) * inv_h; for (var i = 0u; i < N; i = i + 1u) {{ bb[i] = bb[i] + cc * k{j}[i]; }} }}\n", lit(c));
            }
        }
        if tab.gamma_i[st] != 0.0 {
            s += &format!("{ind}{{ let gg = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ bb[i] = bb[i] + gg * ft[i]; }} }}\n", lit(tab.gamma_i[st]));
        }
        s += &format!("{ind}k{st} = solve(lu, bb);\n");
    }
    s += &format!("{ind}y1 = y;\n{ind}for (var i = 0u; i < N; i = i + 1u) {{\n{ind}    er[i] = REAL(0.0);\n");
    for st in 0..tab.stages {
        if tab.m[st] != 0.0 {
            s += &format!("{ind}    y1[i] = y1[i] + REAL({}) * k{st}[i];\n", lit(tab.m[st]));
        }
        if tab.e[st] != 0.0 {
            s += &format!("{ind}    er[i] = er[i] + REAL({}) * k{st}[i];\n", lit(tab.e[st]));
        }
    }
    s += &format!("{ind}}}\n");
    s
}

/// The stage code of an explicit Runge-Kutta step for shaders/robot_adaptive.wgsl, generated from
/// the tableau as method::explicit::adaptive evaluates it (stage sums with a h, then b h, e h
/// and the dense weights d h): inputs y, f0, h, t; outputs k0..k{s-1}, y1, er, r4.
fn explicit_stages(tab: &crate::method::tableau::ExplicitTableau, lit: &dyn Fn(f64) -> String) -> String {
    let ind = "            ";
    let mut s = format!("{ind}let k0 = f0;\n");
    for st in 1..tab.stages {
        s += &format!("{ind}yt = y;\n");
        for (j, &a) in tab.a[st].iter().enumerate() {
            if a != 0.0 {
                s += &format!("{ind}{{ let aa = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ yt[i] = yt[i] + aa * k{j}[i]; }} }}\n", lit(a));
            }
        }
        s += &format!("{ind}let k{st} = rhs(t + REAL({}) * h, yt);\n", lit(tab.c[st]));
    }
    for (name, w, init) in [("y1", tab.b, "y[i]"), ("er", tab.e, "REAL(0.0)"), ("r4", tab.d, "REAL(0.0)")] {
        s += &format!("{ind}for (var i = 0u; i < N; i = i + 1u) {{ {name}[i] = {init}; }}\n");
        for (st, &c) in w.iter().enumerate() {
            if c != 0.0 {
                s += &format!("{ind}{{ let ww = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ {name}[i] = {name}[i] + ww * k{st}[i]; }} }}\n", lit(c));
            }
        }
    }
    s
}

/// Values as the kernel's REAL (f64 or f32) bytes.
fn to_bytes(v: &[f64], f64_: bool) -> Vec<u8> {
    if f64_ {
        bytemuck::cast_slice(v).to_vec()
    } else {
        let f: Vec<f32> = v.iter().map(|x| *x as f32).collect();
        bytemuck::cast_slice(&f).to_vec()
    }
}

/// A kernel's WGSL with the shared model functions (shaders/robot_common.wgsl) appended.
fn kernel_source(kernel: &str) -> String {
    format!("{kernel}\n{}", include_str!("../../shaders/robot_common.wgsl"))
}

/// What the cases of one robot batch must share (the kernel is specialised to it): segments,
/// polynomial order, flow law, pieces per cycle, event roles, min_cycles.
type BatchKey = (usize, usize, u8, usize, usize, usize, usize, u32);

/// One robot case for the kernels: the model parameters (a, b, scaled coefficients, p_t,
/// 1/sqrt(p_t)), the pieces of its cycle (length, u0, slope, window) and its batch key.
fn pack_robot(c: &crate::scene::Case) -> Result<(Vec<f64>, Vec<f64>, BatchKey), GpuError> {
    let spans = c.robot.input.spans();
    let mut pieces = vec![];
    let mut head = None;
    for sp in &spans {
        let (v, order, law, kind) = crate::model::robot::gpu_params_on(&c.robot, sp);
        if kind != 0 {
            return Err(GpuError::Unsupported("sine inputs (transcendentals in f64 shaders)".into()));
        }
        let len = v.len();
        if head.is_none() {
            head = Some((v[..len - 2].to_vec(), order, law));
        }
        pieces.extend([sp.t1 - sp.t0, v[len - 2], v[len - 1], if sp.window == crate::model::Window::Inflate { 0.0 } else { 1.0 }]);
    }
    let (hv, order, law) = head.ok_or_else(|| GpuError::Unsupported("an input without pieces".into()))?;
    let key = (c.robot.n(), order, law, spans.len(), c.events.front, c.events.extender, c.events.rear, c.solver.min_cycles);
    Ok((hv, pieces, key))
}

/// Pack a batch of robot cases for a kernel: per case the model parameters, `solver(case)`
/// (the kernel's solver block) and the pieces; all cases must share one [`BatchKey`].
fn pack_batch(cases: &[crate::scene::Case], solver: impl Fn(&crate::scene::Case) -> Result<Vec<f64>, GpuError>) -> Result<(Vec<f64>, BatchKey), GpuError> {
    let mut flat = vec![];
    let mut shape = None;
    for c in cases {
        let block = solver(c)?;
        let (hv, pieces, key) = pack_robot(c)?;
        if *shape.get_or_insert(key) != key {
            return Err(GpuError::Unsupported("cases of one GPU batch must share segments, order, law, input shape, roles and min_cycles".into()));
        }
        flat.extend(hv);
        flat.extend(block);
        flat.extend(pieces);
    }
    let key = shape.ok_or_else(|| GpuError::Unsupported("an empty batch".into()))?;
    Ok((flat, key))
}

/// Outcomes from the robot kernels' output rows (events, ranges, cycles, status, residual,
/// accepted steps, and with the adaptive kernels rejected steps): the status codes are shared
/// (0 ok, 1 ok by the stall rule, 2 no steady state, 3 max steps, 4 step too small,
/// 5 non-finite), and so are the CPU's messages.
fn decode_robot(cases: &[crate::scene::Case], out: &[f64], out_stride: usize, n: usize, u: f64) -> Vec<crate::sim::Outcome> {
    use crate::sim::{outcome_from, CycleRecord, Outcome, Status};
    cases
        .iter()
        .zip(out.chunks(out_stride))
        .map(|(c, o)| {
            let ev = |k: usize| if o[2 * k] >= 0.0 { Some((o[2 * k], o[2 * k + 1])) } else { None };
            let rec = CycleRecord { events: [ev(0), ev(1), ev(2), ev(3)], x_min: o[8..8 + n].to_vec(), x_max: o[8 + n..8 + 2 * n].to_vec() };
            let cycles = o[8 + 2 * n] as u32;
            let code = o[9 + 2 * n] as u32;
            let residual = o[10 + 2 * n];
            let rejected = if out_stride > 12 + 2 * n { o[12 + 2 * n] as u64 } else { 0 };
            let stats = crate::method::Stats { steps: o[11 + 2 * n] as u64, rejected, ..Default::default() };
            let steady = c.solver.steady_tol.max((64.0 * u).max(0.1 * c.solver.method.rtol().unwrap_or(0.0)));
            match code {
                0 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::Ok, String::new(), residual),
                1 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::Ok,
                    format!("steady at the solver's resolution: residual {residual:.2e} stopped contracting (steady_tol {steady:.1e})"), residual),
                2 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::NoSteadyState,
                    format!("cycle cap {} reached; last cycle changed the state by {residual:.3e} > {steady:.1e}", c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1)), residual),
                _ => {
                    let status = match code {
                        3 => Status::MaxSteps,
                        4 => Status::StepTooSmall,
                        _ => Status::NonFinite,
                    };
                    let why = match status {
                        Status::MaxSteps => format!("the step budget (solver.max_steps = {}) ran out", c.solver.max_steps),
                        Status::StepTooSmall => "the step size fell below what the precision resolves".to_string(),
                        _ => "the state became NaN or infinite".to_string(),
                    };
                    let mut x = Outcome::invalid(n, format!("integration failed in cycle {cycles} on the GPU: {why}"));
                    x.status = status;
                    x.cycles = cycles;
                    x.stats = stats;
                    x
                }
            }
        })
        .collect()
}

/// Specialise a robot kernel to its batch: precision (REAL, MAX_REAL), segments, pieces,
/// polynomial order, flow law, event roles, min_cycles, the per-dispatch step budget and the
/// root-finding tolerance (4 u). Method-specific constants are substituted by the caller.
fn specialise(src: String, f64_: bool, key: BatchKey, budget: u32) -> String {
    let (n, order, law, np, front, ext, rear, min_cycles) = key;
    let u = if f64_ { f64::EPSILON / 2.0 } else { f32::EPSILON as f64 / 2.0 };
    let root_tol = if f64_ { format!("{:e}", 4.0 * u) } else { format!("{:e}", (4.0 * u) as f32) };
    src.replace("MAX_REAL", &if f64_ { format!("{:e}", f64::MAX) } else { format!("{:e}", f32::MAX) })
        .replace("REAL", if f64_ { "f64" } else { "f32" })
        .replace("N_SEG", &n.to_string())
        .replace("N_PIECES", &np.to_string())
        .replace("ORDER", &order.to_string())
        .replace("LAWu", &format!("{law}u"))
        .replace("FRONTu", &format!("{front}u"))
        .replace("EXTu", &format!("{ext}u"))
        .replace("REARu", &format!("{rear}u"))
        .replace("MIN_CYCLESu", &format!("{min_cycles}u"))
        .replace("STEP_BUDGETu", &format!("{budget}u"))
        .replace("ROOT_TOL", &root_tol)
}

/// GPU failures, as values (never panics).
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter was found.
    #[error("no GPU adapter found (on Linux without a GPU: apt-get install mesa-vulkan-drivers libvulkan1)")]
    NoAdapter,
    /// f64 was asked for but the adapter lacks SHADER_F64.
    #[error("adapter {0} has no SHADER_F64; use --precision f32")]
    NoF64(String),
    /// Device creation failed.
    #[error("cannot open the GPU device: {0}")]
    Device(String),
    /// Shader or pipeline validation failed.
    #[error("GPU validation error: {0}")]
    Validation(String),
    /// The driver cut a shader loop short (lavapipe bounds every loop to 65,535 iterations);
    /// detected from the step count, never returned as a result.
    #[error("case {case}: the GPU driver stopped the integration early ({steps} steps, {expected} expected); long cases need time-sliced dispatches")]
    Truncated {
        /// Case index in the batch.
        case: usize,
        /// Steps the kernel reports.
        steps: u64,
        /// Steps the completed cycles must have taken.
        expected: u64,
    },
    /// The cases cannot run on the GPU.
    #[error("not supported on the GPU: {0}")]
    Unsupported(String),
    /// Mapping the result buffer failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// The driver reported an uncaptured error or lost the device (a reset, a watchdog, a
    /// removed GPU); the context cannot be used any more.
    #[error("{0}; no results from this run are used (rerun, or use --backend cpu)")]
    Lost(String),
}

/// Timestamp queries of some compute passes (begin and end of each).
struct PassTimer {
    qs: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    n: u32,
}

impl PassTimer {
    fn writes(t: &Option<PassTimer>, pass: u32) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        t.as_ref().map(|t| wgpu::ComputePassTimestampWrites { query_set: &t.qs, beginning_of_pass_write_index: Some(2 * pass), end_of_pass_write_index: Some(2 * pass + 1) })
    }
    fn resolve(t: &Option<PassTimer>, enc: &mut wgpu::CommandEncoder) {
        if let Some(t) = t {
            enc.resolve_query_set(&t.qs, 0..t.n, &t.resolve, 0);
            enc.copy_buffer_to_buffer(&t.resolve, 0, &t.read, 0, 8 * t.n as u64);
        }
    }
}

/// A wgpu device and queue, created once and reused.
pub struct GpuContext {
    /// Whether timestamp queries time the dispatches.
    timestamps: bool,
    /// GPU time of the timed passes so far, in ns.
    kernel_ns: std::sync::Mutex<f64>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The first uncaptured error or device loss the driver reported (wgpu's default is to
    /// panic on them); every GPU call checks it and returns [`GpuError::Lost`].
    fault: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    /// Adapter name.
    pub adapter: String,
    /// Whether f64 shaders can run.
    pub f64: bool,
}

impl GpuContext {
    /// Open the first adapter of the primary backends, with SHADER_F64 when it has it.
    pub fn new() -> Result<Self, GpuError> {
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let adapter = adapters.into_iter().next().ok_or(GpuError::NoAdapter)?;
        let f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let name = adapter.get_info().name;
        let dd = wgpu::DeviceDescriptor {
            label: Some("softsweep"),
            required_features: (if f64 { wgpu::Features::SHADER_F64 } else { wgpu::Features::empty() })
                | if timestamps { wgpu::Features::TIMESTAMP_QUERY } else { wgpu::Features::empty() },
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&dd)).map_err(|e| GpuError::Device(e.to_string()))?;
        let fault = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
        let record = |f: &std::sync::Arc<std::sync::Mutex<Option<String>>>, m: String| {
            if let Ok(mut g) = f.lock() {
                g.get_or_insert(m);
            }
        };
        {
            let f = fault.clone();
            device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| record(&f, format!("GPU error: {e}"))));
            let f = fault.clone();
            device.set_device_lost_callback(move |reason, msg| record(&f, format!("GPU device lost ({reason:?}): {msg}")));
        }
        Ok(GpuContext { timestamps, kernel_ns: std::sync::Mutex::new(0.0), device, queue, fault, adapter: name, f64 })
    }

    /// The recorded fault, if any, as an error.
    fn check(&self) -> Result<(), GpuError> {
        match self.fault.lock().ok().and_then(|g| g.clone()) {
            Some(m) => Err(GpuError::Lost(m)),
            None => Ok(()),
        }
    }

    /// Destroy the device now (what a driver reset does to a running sweep); every later call
    /// on this context returns [`GpuError::Lost`]. A new context needs [`GpuContext::new`].
    pub fn destroy(&self) {
        self.device.destroy();
        let _ = self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: None });
        if let Ok(mut g) = self.fault.lock() {
            g.get_or_insert_with(|| "GPU device destroyed".to_string());
        }
    }

    /// Cases per dispatch for kernels that keep `bytes_per_case` bytes in their largest
    /// binding: within the storage binding and buffer limits and 65,535 workgroups of 64.
    pub fn max_cases(&self, bytes_per_case: usize) -> usize {
        let lim = self.device.limits();
        let by_groups = lim.max_compute_workgroups_per_dimension as usize * 64;
        let by_binding = lim.max_storage_buffer_binding_size as usize / bytes_per_case.max(1);
        let by_buffer = lim.max_buffer_size as usize / bytes_per_case.max(1);
        by_groups.min(by_binding).min(by_buffer).max(1)
    }

    /// Compile a compute pipeline (entry `main`), turning validation errors into values.
    fn pipeline(&self, src: String) -> Result<wgpu::ComputePipeline, GpuError> {
        self.check()?;
        // SOFTSWEEP_DUMP_WGSL=DIR writes every specialised kernel there (for debugging shaders).
        if let Some(dir) = std::env::var_os("SOFTSWEEP_DUMP_WGSL") {
            let name = format!("kernel-{:016x}.wgsl", src.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3)));
            let _ = std::fs::write(std::path::Path::new(&dir).join(name), &src);
        }
        let dev = &self.device;
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(src.into()) });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(GpuError::Validation(e.to_string())),
            None => Ok(pipeline),
        }
    }

    /// The one readback helper: map a MAP_READ buffer after the queued work and return its
    /// values as f64.
    fn read_back(&self, b: &wgpu::Buffer, f64_: bool) -> Result<Vec<f64>, GpuError> {
        let bytes = self.map_bytes(b)?;
        Ok(if f64_ {
            bytemuck::pod_collect_to_vec::<u8, f64>(&bytes)
        } else {
            bytemuck::pod_collect_to_vec::<u8, f32>(&bytes).into_iter().map(|x| x as f64).collect()
        })
    }

    /// Map a MAP_READ buffer after the queued work and copy its bytes out.
    fn map_bytes(&self, b: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        self.check()?;
        let slice = b.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: None }).map_err(|e| GpuError::Readback(e.to_string()))?;
        self.check()?;
        rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
        let out = slice.get_mapped_range().map_err(|e| GpuError::Readback(format!("{e:?}")))?.to_vec();
        b.unmap();
        Ok(out)
    }

    /// Timestamp queries for `passes` compute passes, when the device has TIMESTAMP_QUERY.
    fn timer(&self, passes: u32) -> Option<PassTimer> {
        if !self.timestamps || passes == 0 {
            return None;
        }
        let n = 2 * passes;
        let qs = self.device.create_query_set(&wgpu::QuerySetDescriptor { label: None, ty: wgpu::QueryType::Timestamp, count: n });
        let size = 8 * n as u64;
        let resolve = self.device.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let read = self.device.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        Some(PassTimer { qs, resolve, read, n })
    }

    /// After the submission holding the timed passes: add their GPU time to the total.
    fn collect(&self, t: Option<PassTimer>) -> Result<(), GpuError> {
        let Some(t) = t else { return Ok(()) };
        let ts = bytemuck::pod_collect_to_vec::<u8, u64>(&self.map_bytes(&t.read)?);
        let period = self.queue.get_timestamp_period() as f64;
        let ns: f64 = ts.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64 * period).sum();
        if let Ok(mut k) = self.kernel_ns.lock() {
            *k += ns;
        }
        Ok(())
    }

    /// GPU time of all dispatches so far, in s, measured with timestamp queries; None when the
    /// adapter has no TIMESTAMP_QUERY.
    pub fn kernel_seconds(&self) -> Option<f64> {
        self.timestamps.then(|| self.kernel_ns.lock().map(|k| *k * 1e-9).unwrap_or(0.0))
    }

    /// Run one compute kernel `src` (entry `main`, bindings: read-only inputs, then one
    /// read-write output of `out_len` values) over `items` invocations; returns the output.
    fn run_kernel(&self, src: String, inputs: &[Vec<f64>], out_len: usize, items: u32, f64_: bool) -> Result<Vec<f64>, GpuError> {
        let bytes = |v: &[f64]| to_bytes(v, f64_);
        let dev = &self.device;
        let pipeline = self.pipeline(src)?;
        use wgpu::util::DeviceExt;
        let in_bufs: Vec<wgpu::Buffer> = inputs
            .iter()
            .map(|v| dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &bytes(v), usage: wgpu::BufferUsages::STORAGE }))
            .collect();
        let size = (out_len * if f64_ { 8 } else { 4 }) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let rbuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let layout = pipeline.get_bind_group_layout(0);
        let mut entries: Vec<wgpu::BindGroupEntry> =
            in_bufs.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        entries.push(wgpu::BindGroupEntry { binding: in_bufs.len() as u32, resource: obuf.as_entire_binding() });
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries: &entries });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let timer = self.timer(1);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: PassTimer::writes(&timer, 0) });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(items.div_ceil(64), 1, 1);
        }
        PassTimer::resolve(&timer, &mut enc);
        enc.copy_buffer_to_buffer(&obuf, 0, &rbuf, 0, size);
        self.queue.submit([enc.finish()]);
        let out = self.read_back(&rbuf, f64_)?;
        self.collect(timer)?;
        Ok(out)
    }

    /// Run a time-sliced kernel: bindings 0 = inputs (read), 1 = outputs (`out_len` values),
    /// 2 = per-case state (`state`, stride `st_stride`, status at `status_at`: < 0 while
    /// running). Dispatches until every case has finished, reading the statuses back after
    /// every `per_check` dispatches; at most `max_dispatches`.
    #[allow(clippy::too_many_arguments)]
    fn run_sliced(
        &self,
        src: String,
        input: &[f64],
        state: &[f64],
        st_stride: usize,
        status_at: usize,
        out_len: usize,
        items: u32,
        f64_: bool,
        max_dispatches: u64,
    ) -> Result<Vec<f64>, GpuError> {
        let w = if f64_ { 8 } else { 4 };
        let bytes = |v: &[f64]| to_bytes(v, f64_);
        let read = |b: &wgpu::Buffer| self.read_back(b, f64_);
        let dev = &self.device;
        let pipeline = self.pipeline(src)?;
        use wgpu::util::DeviceExt;
        let ibuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &bytes(input), usage: wgpu::BufferUsages::STORAGE });
        let osize = (out_len * w) as u64;
        let ssize = (state.len() * w) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: osize, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let sbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: &bytes(state),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        let oread = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: osize, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let sread = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: ssize, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let layout = pipeline.get_bind_group_layout(0);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: ibuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: obuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: sbuf.as_entire_binding() },
            ],
        });
        let per_check = 4u64;
        let mut dispatched = 0u64;
        loop {
            let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            let timer = self.timer(per_check as u32);
            for k in 0..per_check {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: PassTimer::writes(&timer, k as u32) });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(items.div_ceil(64), 1, 1);
            }
            dispatched += per_check;
            PassTimer::resolve(&timer, &mut enc);
            enc.copy_buffer_to_buffer(&sbuf, 0, &sread, 0, ssize);
            self.queue.submit([enc.finish()]);
            let st = read(&sread)?;
            self.collect(timer)?;
            let running = st.chunks(st_stride).filter(|c| c[status_at] < 0.0).count();
            if running == 0 {
                break;
            }
            if dispatched >= max_dispatches {
                return Err(GpuError::Readback(format!("{running} cases still running after {dispatched} dispatches")));
            }
        }
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        enc.copy_buffer_to_buffer(&obuf, 0, &oread, 0, osize);
        self.queue.submit([enc.finish()]);
        read(&oread)
    }

    /// Whole cases with fixed-step RK4 (shaders/robot_rk4.wgsl), one invocation per case,
    /// time-sliced: each dispatch advances every case by at most [`STEP_BUDGET`] steps.
    /// All cases must share the segment count, polynomial order, flow law kind, input shape
    /// (linear pieces: square or trapezoid), event roles and min_cycles; steady-state mode runs
    /// without Anderson acceleration (use `accelerate = false` on the CPU to compare).
    pub fn run_rk4(&self, cases: &[crate::scene::Case], f64_: bool) -> Result<Vec<crate::sim::Outcome>, GpuError> {
        use crate::method::Method;
        if f64_ && !self.f64 {
            return Err(GpuError::NoF64(self.adapter.clone()));
        }
        let Some(first) = cases.first() else { return Ok(vec![]) };
        let n = first.robot.n();
        let u = if f64_ { f64::EPSILON / 2.0 } else { f32::EPSILON as f64 / 2.0 };
        let (flat, key) = pack_batch(cases, |c| {
            let Method::Rk4 { dt } = c.solver.method else {
                return Err(GpuError::Unsupported(format!("method {}: this kernel runs rk4", c.solver.method.name())));
            };
            Ok(vec![
                dt,
                c.solver.cycles.unwrap_or(0) as f64,
                c.solver.steady_tol.max(64.0 * u),
                c.solver.max_cycles.max(1) as f64,
                c.solver.max_steps as f64,
                c.events.anchor - 1.0,
                c.events.contact - 1.0,
            ])
        })?;
        let lit = |x: f64| if f64_ { format!("{x:e}") } else { format!("{:e}", x as f32) };
        let tab = crate::method::tableau::RK4;
        let src = specialise(kernel_source(include_str!("../../shaders/robot_rk4.wgsl")), f64_, key, STEP_BUDGET)
            .replace("RK_A21", &lit(tab.a[1][0]))
            .replace("RK_A32", &lit(tab.a[2][1]))
            .replace("RK_A43", &lit(tab.a[3][2]))
            .replace("RK_C2", &lit(tab.c[1]))
            .replace("RK_C3", &lit(tab.c[2]))
            .replace("RK_C4", &lit(tab.c[3]))
            .replace("RK_B1", &lit(tab.b[0]))
            .replace("RK_B2", &lit(tab.b[1]))
            .replace("RK_B3", &lit(tab.b[2]))
            .replace("RK_B4", &lit(tab.b[3]));
        let out_stride = 8 + 2 * n + 4;
        // Initial state: at rest, cycle 1, piece 0, step 0, running; events not found.
        let st_stride = 5 * n + 16;
        let mut state = vec![0.0; st_stride * cases.len()];
        let mut most_steps = 0u64;
        for (k, c) in cases.iter().enumerate() {
            let s0 = &mut state[k * st_stride..(k + 1) * st_stride];
            for e in 0..8 {
                s0[5 * n + e] = -1.0;
            }
            s0[5 * n + 8] = 1.0;
            s0[5 * n + 13] = -1.0;
            let Method::Rk4 { dt } = c.solver.method else { unreachable!() };
            let per_cycle: u64 = c.robot.input.spans().iter().map(|sp| ((sp.t1 - sp.t0) / dt).ceil().max(1.0) as u64 + 1).sum();
            let cyc = c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1) as u64;
            most_steps = most_steps.max((per_cycle * cyc).min(c.solver.max_steps + 1));
        }
        let max_dispatches = most_steps / STEP_BUDGET as u64 + 8;
        let out = self.run_sliced(src, &flat, &state, st_stride, 5 * n + 13, out_stride * cases.len(), cases.len() as u32, f64_, max_dispatches)?;
        // Fixed steps: a cycle has a known number of steps; a mismatch means the driver cut a
        // loop short, and the result is refused rather than returned.
        for (k, (c, o)) in cases.iter().zip(out.chunks(out_stride)).enumerate() {
            let code = o[9 + 2 * n] as u32;
            if code == 0 || code == 2 {
                let Method::Rk4 { dt } = c.solver.method else { unreachable!() };
                let per_cycle: u64 = c
                    .robot
                    .input
                    .spans()
                    .iter()
                    .map(|sp| {
                        let len = sp.t1 - sp.t0;
                        if f64_ {
                            (len / dt - 1e-9).ceil().max(1.0) as u64
                        } else {
                            ((len as f32) / (dt as f32) - 1e-9f32).ceil().max(1.0) as u64
                        }
                    })
                    .sum();
                let expected = per_cycle * o[8 + 2 * n] as u64;
                let steps = o[11 + 2 * n] as u64;
                if steps != expected {
                    return Err(GpuError::Truncated { case: k, steps, expected });
                }
            }
        }
        Ok(decode_robot(cases, &out, out_stride, n, u))
    }

    /// Whole cases with adaptive RODAS4 (shaders/robot_adaptive.wgsl, METHOD 0), one invocation per case,
    /// time-sliced: each dispatch makes at most [`RODAS_BUDGET`] step attempts per case. The
    /// same algorithm as the CPU reference (step control, events, steady state with the stall
    /// rule and Anderson acceleration), so f64 results match it to rounding.
    pub fn run_rodas4(&self, cases: &[crate::scene::Case], f64_: bool) -> Result<Vec<crate::sim::Outcome>, GpuError> {
        self.run_adaptive(cases, f64_, false)
    }

    /// Whole cases with adaptive Dormand-Prince 5(4) (shaders/robot_adaptive.wgsl, METHOD 1), as
    /// [`GpuContext::run_rodas4`] does with RODAS4: the CPU algorithm, Shampine's dense output
    /// for the events.
    pub fn run_dopri5(&self, cases: &[crate::scene::Case], f64_: bool) -> Result<Vec<crate::sim::Outcome>, GpuError> {
        self.run_adaptive(cases, f64_, true)
    }

    fn run_adaptive(&self, cases: &[crate::scene::Case], f64_: bool, dopri: bool) -> Result<Vec<crate::sim::Outcome>, GpuError> {
        use crate::method::Method;
        if f64_ && !self.f64 {
            return Err(GpuError::NoF64(self.adapter.clone()));
        }
        let Some(first) = cases.first() else { return Ok(vec![]) };
        let n = first.robot.n();
        let u = if f64_ { f64::EPSILON / 2.0 } else { f32::EPSILON as f64 / 2.0 };
        let (flat, key) = pack_batch(cases, |c| {
            let m = if f64_ { crate::sim::clamp_tolerances::<f64>(c.solver.method) } else { crate::sim::clamp_tolerances::<f32>(c.solver.method) };
            let (rtol, atol) = match m {
                Method::Rodas4 { rtol, atol } if !dopri => (rtol, atol),
                Method::Dopri5 { rtol, atol } if dopri => (rtol, atol),
                _ => return Err(GpuError::Unsupported(format!("method {}: this kernel runs {}", m.name(), if dopri { "dopri5" } else { "rodas4" }))),
            };
            // sim::run_n's steady-state tolerances.
            let steady = c.solver.steady_tol.max((64.0 * u).max(0.1 * rtol));
            let stall = steady.max(10.0 * rtol);
            let accelerate = c.solver.cycles.is_none() && c.solver.accelerate;
            Ok(vec![
                rtol,
                atol,
                c.solver.cycles.unwrap_or(0) as f64,
                steady,
                stall,
                c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1) as f64,
                c.solver.max_steps as f64,
                c.events.anchor - 1.0,
                c.events.contact - 1.0,
                if accelerate { 1.0 } else { 0.0 },
                0.0,
            ])
        })?;
        let lit = |x: f64| if f64_ { format!("{x:e}") } else { format!("{:e}", x as f32) };
        let src = kernel_source(include_str!("../../shaders/robot_adaptive.wgsl"))
            .replace("__ROSENBROCK_STAGES__", &rodas_stages(&crate::method::tableau::RODAS4, &lit))
            .replace("__EXPLICIT_STAGES__", &explicit_stages(&crate::method::tableau::DOPRI5, &lit))
            .replace("METHODu", if dopri { "1u" } else { "0u" })
            .replace("EXPO_Nu", &format!("{}u", crate::method::dyadic(0.2 - 0.75 * 0.04, crate::method::DYADIC_BITS)))
            .replace("BETA_Nu", &format!("{}u", crate::method::dyadic(0.04, crate::method::DYADIC_BITS)))
            .replace("INIT_Nu", &format!("{}u", crate::method::dyadic(0.2, 8)));
        let src = specialise(src.replace("TINY", &if f64_ { format!("{:e}", f64::MIN_POSITIVE) } else { format!("{:e}", f32::MIN_POSITIVE) }), f64_, key, RODAS_BUDGET)
            .replace("U_ROUND", &lit(u))
            .replace("JAC_FLOOR", &lit(1e3 * u))
            .replace("SECANT_BELOW", &lit(crate::model::robot::SECANT_BELOW))
            .replace("GAMMA", &lit(crate::method::tableau::RODAS4.gamma));
        let out_stride = 8 + 2 * n + 6;
        let (st_stride, s_scal) = (7 * n + 8 + 17, 7 * n + 8);
        let mut state = vec![0.0; st_stride * cases.len()];
        let mut most = 0u64;
        for (k, c) in cases.iter().enumerate() {
            let s0 = &mut state[k * st_stride..(k + 1) * st_stride];
            for e in 0..8 {
                s0[4 * n + e] = -1.0;
            }
            s0[s_scal] = 1.0; // cycle 1
            s0[s_scal + 2] = -1.0; // piece not started
            s0[s_scal + 8] = -1.0; // running
            most = most.max(c.solver.max_steps);
        }
        // Each dispatch makes RODAS_BUDGET attempts (a piece start or end costs one slot).
        let max_dispatches = most.saturating_mul(2) / RODAS_BUDGET as u64 + 64;
        let out = self.run_sliced(src, &flat, &state, st_stride, s_scal + 8, out_stride * cases.len(), cases.len() as u32, f64_, max_dispatches)?;
        Ok(decode_robot(cases, &out, out_stride, n, u))
    }

    /// f(x) of the robot for every state in `states` (N values each, scaled as the model's
    /// x = V - 1), in f32 or f64 on the GPU.
    pub fn robot_rhs(&self, params: &[f64], n: usize, order: usize, law: u8, states: &[f64], f64_: bool) -> Result<Vec<f64>, GpuError> {
        if f64_ && !self.f64 {
            return Err(GpuError::NoF64(self.adapter.clone()));
        }
        let src = kernel_source(include_str!("../../shaders/robot_rhs.wgsl"))
            .replace("REAL", if f64_ { "f64" } else { "f32" })
            .replace("N_SEG", &n.to_string())
            .replace("ORDER", &order.to_string())
            .replace("LAWu", &format!("{law}u"));
        self.run_kernel(src, &[params.to_vec(), states.to_vec()], states.len(), (states.len() / n) as u32, f64_)
    }
}

/// Uniform block of `shaders/free.wgsl` (`struct FreeUniform`); its size is checked against
/// the WGSL struct in tests/gpu.rs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FreeUniform {
    /// First case of the dispatch (range mode).
    pub base: u32,
    /// Cases in the dispatch.
    pub count: u32,
    /// Bit 0: full outputs; bit 1: cases from the list binding.
    pub mode: u32,
    /// Padding.
    pub pad: u32,
    /// Per slot (alpha, beta, gamma, volume): number of values.
    pub len: [u32; 4],
    /// Per slot: the slot index of case i is (i / stride) % len.
    pub stride: [u32; 4],
    /// Per slot: offset of its values in the table.
    pub off: [u32; 4],
}

/// Values per case in the full-output mode of `shaders/free.wgsl`.
pub const FREE_FULL_STRIDE: usize = 9;

/// The FREE kernel's source for a scene and precision.
pub fn free_source(spiral: bool, f64_: bool) -> String {
    let u = if f64_ { f64::EPSILON / 2.0 } else { f32::EPSILON as f64 / 2.0 };
    include_str!("../../shaders/free.wgsl")
        .replace("MAX_REAL", &if f64_ { format!("{:e}", f64::MAX) } else { format!("{:e}", f32::MAX) })
        .replace("REAL", if f64_ { "f64" } else { "f32" })
        .replace("SPIRALu", if spiral { "1u" } else { "0u" })
        .replace("MAX_NEWTONu", &format!("{}u", crate::model::free::MAX_NEWTON))
        .replace("U_ROUND", &format!("{u:e}"))
}

/// The table binding and the uniform's per-slot fields of a FREE scene.
fn free_table(scene: &crate::scene::free::FreeScene) -> (Vec<f64>, FreeUniform) {
    use crate::model::free::Fiber;
    let o = &scene.objective;
    let mut tab = vec![scene.radius, scene.length, o.helix_radius, o.lambda_x, o.twist];
    tab.extend(o.q);
    let mut u = FreeUniform::default();
    for (k, (vals, stride, len)) in scene.slot_tables().into_iter().enumerate() {
        u.off[k] = tab.len() as u32;
        u.stride[k] = stride as u32;
        u.len[k] = len as u32;
        for v in vals {
            if k == 3 {
                tab.push(v);
            } else {
                let f = Fiber::from_deg(if v.is_nan() { 0.0 } else { v });
                tab.extend([f.c, f.s, f.sign]);
            }
        }
    }
    (tab, u)
}

impl GpuContext {
    /// Run the FREE kernel over `items` cases: from `base` on, or the cases in `list`.
    #[allow(clippy::too_many_arguments)]
    fn free_dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        tab: &wgpu::Buffer,
        mut uni: FreeUniform,
        list: Option<&[u32]>,
        items: usize,
        full: bool,
        f64_: bool,
    ) -> Result<Vec<f64>, GpuError> {
        use wgpu::util::DeviceExt;
        let dev = &self.device;
        let stride = if full { FREE_FULL_STRIDE } else { 2 };
        uni.count = items as u32;
        uni.mode = (full as u32) | if list.is_some() { 2 } else { 0 };
        let ubuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: bytemuck::bytes_of(&uni), usage: wgpu::BufferUsages::UNIFORM });
        let dummy = [0u32];
        let lbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(list.unwrap_or(&dummy)),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (items.max(1) * stride * if f64_ { 8 } else { 4 }) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let rbuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let layout = pipeline.get_bind_group_layout(0);
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: tab.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: lbuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: obuf.as_entire_binding() },
            ],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let timer = self.timer(1);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: PassTimer::writes(&timer, 0) });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((items as u32).div_ceil(64), 1, 1);
        }
        PassTimer::resolve(&timer, &mut enc);
        enc.copy_buffer_to_buffer(&obuf, 0, &rbuf, 0, size);
        self.queue.submit([enc.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(e.to_string()));
        }
        let mut v = self.read_back(&rbuf, f64_)?;
        self.collect(timer)?;
        v.truncate(items * stride);
        Ok(v)
    }

    /// Cases per FREE dispatch: within 65,535 workgroups of 64 and the adapter's storage
    /// binding size for the full-output stride.
    fn free_chunk(&self, f64_: bool) -> usize {
        self.max_cases(FREE_FULL_STRIDE * if f64_ { 8 } else { 4 }).max(64)
    }

    fn free_setup(&self, scene: &crate::scene::free::FreeScene, f64_: bool) -> Result<(wgpu::ComputePipeline, wgpu::Buffer, FreeUniform), GpuError> {
        use wgpu::util::DeviceExt;
        if f64_ && !self.f64 {
            return Err(GpuError::NoF64(self.adapter.clone()));
        }
        let pipeline = self.pipeline(free_source(scene.spiral, f64_))?;
        let (tab, uni) = free_table(scene);
        let tbuf = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &to_bytes(&tab, f64_), usage: wgpu::BufferUsages::STORAGE });
        Ok((pipeline, tbuf, uni))
    }

    /// Rank FREE cases on the GPU (shaders/free.wgsl, cost and status per case), in chunks;
    /// the k best are chosen on the host by (cost, case), as on the CPU.
    pub fn free_rank(
        &self,
        scene: &crate::scene::free::FreeScene,
        k: usize,
        range: std::ops::Range<usize>,
        f64_: bool,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<crate::backend::cpu::free::Ranking, GpuError> {
        use crate::model::free::Status;
        let (pipeline, tbuf, mut uni) = self.free_setup(scene, f64_)?;
        let chunk = self.free_chunk(f64_);
        let mut rank = crate::backend::cpu::free::Ranking::default();
        let mut start = range.start;
        while start < range.end {
            let end = (start + chunk).min(range.end);
            uni.base = start as u32;
            let v = self.free_dispatch(&pipeline, &tbuf, uni, None, end - start, false, f64_)?;
            for (j, c) in v.chunks_exact(2).enumerate() {
                rank.offer(k, c[0], start + j, Status::from_code(c[1] as u32));
            }
            progress(end - range.start);
            start = end;
        }
        Ok(rank)
    }

    /// Every output of the listed FREE cases on the GPU.
    pub fn free_evaluate(&self, scene: &crate::scene::free::FreeScene, cases: &[usize], f64_: bool) -> Result<Vec<crate::model::free::FreeOutcome>, GpuError> {
        use crate::model::free::{FreeOutcome, Status};
        let (pipeline, tbuf, uni) = self.free_setup(scene, f64_)?;
        let chunk = self.free_chunk(f64_);
        let mut out = Vec::with_capacity(cases.len());
        for part in cases.chunks(chunk) {
            let list: Vec<u32> = part.iter().map(|&i| i as u32).collect();
            let v = self.free_dispatch(&pipeline, &tbuf, uni, Some(&list), part.len(), true, f64_)?;
            for c in v.chunks_exact(FREE_FULL_STRIDE) {
                let straight = c[4] < 0.0;
                let (rho, tphi) = if straight { (f64::INFINITY, f64::INFINITY) } else { (c[4], c[6]) };
                out.push(FreeOutcome::from_raw(Status::from_code(c[0] as u32), c[1], c[2], c[3], rho, c[5], tphi, c[7], c[8], scene.spiral));
            }
        }
        Ok(out)
    }
}
