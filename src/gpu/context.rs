//! The wgpu context: one device and queue per process, the pipeline cache, readback, timing
//! and the two dispatch paths.

use super::{to_bytes, Binding, GpuError, Kernel};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The running-flags pass of [`GpuContext::run_sliced`]: flags[k] = 1 while case k's status
/// (state slot STATUS_AT of stride STRIDE) is negative, else 0.
const STATUS_WGSL: &str = "
override STRIDE: u32;
override STATUS_AT: u32;
@group(0) @binding(0) var<storage, read> st: array<REAL>;
@group(0) @binding(1) var<storage, read_write> flags: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= arrayLength(&flags) || (k + 1u) * STRIDE > arrayLength(&st)) {
        return;
    }
    flags[k] = select(0u, 1u, st[k * STRIDE + STATUS_AT] < REAL(0.0));
}
";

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
    kernel_ns: Mutex<f64>,
    /// Wall time spent building pipelines so far (shader module and pipeline creation), in s.
    pipeline_s: Mutex<f64>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The first uncaptured error or device loss the driver reported (wgpu's default is to
    /// panic on them); every GPU call checks it and returns [`GpuError::Lost`].
    fault: Arc<Mutex<Option<String>>>,
    /// Compiled pipelines by [`Kernel::key`].
    cache: Mutex<HashMap<u64, Arc<wgpu::ComputePipeline>>>,
    /// Pipelines compiled so far (cache misses).
    compiled: Mutex<usize>,
    /// The double-f32 check's result on this adapter, once run.
    ds: OnceLock<super::ds::DsCheck>,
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
        let fault = Arc::new(Mutex::new(None::<String>));
        let record = |f: &Arc<Mutex<Option<String>>>, m: String| {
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
        Ok(GpuContext { timestamps, kernel_ns: Mutex::new(0.0), pipeline_s: Mutex::new(0.0), device, queue, fault, cache: Mutex::new(HashMap::new()), compiled: Mutex::new(0), ds: OnceLock::new(), adapter: name, f64 })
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

    /// The compute pipeline of a kernel (entry `main`), compiled on first use and cached by
    /// [`Kernel::key`]; validation errors become values.
    pub fn pipeline(&self, k: &Kernel) -> Result<Arc<wgpu::ComputePipeline>, GpuError> {
        self.check()?;
        let key = k.key();
        if let Some(p) = self.cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Ok(p);
        }
        // SOFTSWEEP_DUMP_WGSL=DIR writes every specialised kernel there (for debugging shaders).
        if let Some(dir) = std::env::var_os("SOFTSWEEP_DUMP_WGSL") {
            let _ = std::fs::write(std::path::Path::new(&dir).join(format!("{}-{key:016x}.wgsl", k.label)), k.resolved_source());
        }
        let dev = &self.device;
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let t0 = std::time::Instant::now();
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(k.label), source: wgpu::ShaderSource::Wgsl(k.source.as_str().into()) });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(k.label),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &k.constants, ..Default::default() },
            cache: None,
        });
        if let Ok(mut s) = self.pipeline_s.lock() {
            *s += t0.elapsed().as_secs_f64();
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(format!("{}: {e}", k.label)));
        }
        let p = Arc::new(pipeline);
        if let Ok(mut c) = self.cache.lock() {
            c.insert(key, p.clone());
        }
        if let Ok(mut n) = self.compiled.lock() {
            *n += 1;
        }
        Ok(p)
    }

    /// Pipelines compiled so far (each specialisation once).
    pub fn pipelines_compiled(&self) -> usize {
        self.compiled.lock().map(|n| *n).unwrap_or(0)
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

    /// A MAP_READ buffer of u32 after the queued work.
    fn read_words(&self, b: &wgpu::Buffer) -> Result<Vec<u32>, GpuError> {
        Ok(bytemuck::pod_collect_to_vec::<u8, u32>(&self.map_bytes(b)?))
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

    /// Whether double-f32 arithmetic (shaders/ds.wgsl) is error-free on this adapter:
    /// [`super::ds::check`] on its inputs, run once per context. A kernel that needs it is
    /// refused where it is not, rather than run with f32's rounding in its place.
    pub fn double_f32(&self) -> Result<super::ds::DsCheck, GpuError> {
        if let Some(c) = self.ds.get() {
            return Ok(*c);
        }
        let c = super::ds::check(self, &super::ds::check_inputs())?;
        Ok(*self.ds.get_or_init(|| c))
    }

    /// GPU time of all dispatches so far, in s, measured with timestamp queries; None when the
    /// adapter has no TIMESTAMP_QUERY.
    pub fn kernel_seconds(&self) -> Option<f64> {
        self.timestamps.then(|| self.kernel_ns.lock().map(|k| *k * 1e-9).unwrap_or(0.0))
    }

    /// Wall time the driver took to build the pipelines compiled so far, in s (shader module
    /// and pipeline creation: on lavapipe Mesa's shader passes; its LLVM code generation, where
    /// Mesa's disk cache misses, runs at the first dispatch and counts in [`Self::kernel_seconds`]).
    pub fn pipeline_seconds(&self) -> f64 {
        self.pipeline_s.lock().map(|s| *s).unwrap_or(0.0)
    }

    /// One pass of kernel `k` over `items` invocations (workgroups of 64): `inputs` are bound
    /// at bindings 0.. in order, then one read-write REAL output of `out_len` values, which is
    /// returned.
    pub fn run(&self, k: &Kernel, inputs: &[Binding], out_len: usize, items: usize, f64_: bool) -> Result<Vec<f64>, GpuError> {
        use wgpu::util::DeviceExt;
        let dev = &self.device;
        let pipeline = self.pipeline(k)?;
        let bufs: Vec<wgpu::Buffer> = inputs
            .iter()
            .map(|b| {
                let (contents, usage): (Vec<u8>, _) = match b {
                    Binding::Uniform(u) => (u.to_vec(), wgpu::BufferUsages::UNIFORM),
                    Binding::Reals(v) => (to_bytes(if v.is_empty() { &[0.0] } else { v }, f64_), wgpu::BufferUsages::STORAGE),
                    Binding::Words(v) => (bytemuck::cast_slice(if v.is_empty() { &[0u32] } else { v }).to_vec(), wgpu::BufferUsages::STORAGE),
                };
                dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &contents, usage })
            })
            .collect();
        let size = (out_len.max(1) * if f64_ { 8 } else { 4 }) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let rbuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let layout = pipeline.get_bind_group_layout(0);
        let mut entries: Vec<wgpu::BindGroupEntry> = bufs.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        entries.push(wgpu::BindGroupEntry { binding: bufs.len() as u32, resource: obuf.as_entire_binding() });
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries: &entries });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let timer = self.timer(1);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: PassTimer::writes(&timer, 0) });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((items as u32).div_ceil(64), 1, 1);
        }
        PassTimer::resolve(&timer, &mut enc);
        enc.copy_buffer_to_buffer(&obuf, 0, &rbuf, 0, size);
        self.queue.submit([enc.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(format!("{}: {e}", k.label)));
        }
        let mut out = self.read_back(&rbuf, f64_)?;
        self.collect(timer)?;
        out.truncate(out_len);
        Ok(out)
    }

    /// Run a time-sliced kernel: bindings 0 = inputs (read), 1 = outputs (`out_len` values),
    /// 2 = per-case state (`state`, stride `st_stride`, status at `status_at`: < 0 while
    /// running), 3 = the running cases (u32: their count, then their indices; invocation k
    /// runs case running[k + 1]). Dispatches until every case has finished; after every
    /// dispatch a small pass ([`STATUS_WGSL`]) gathers one running flag per case, only those
    /// flags come back (4 bytes a case, not the state), and the running cases are compacted
    /// into the first invocations, so that a workgroup is not held by lanes whose cases are
    /// done (issue 18, part 3); at most `max_dispatches`.
    #[allow(clippy::too_many_arguments)]
    pub fn run_sliced(
        &self,
        k: &Kernel,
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
        let pipeline = self.pipeline(k)?;
        use wgpu::util::DeviceExt;
        let ibuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &bytes(input), usage: wgpu::BufferUsages::STORAGE });
        let osize = (out_len * w) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: osize, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let sbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: &bytes(state),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let oread = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: osize, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let mut active: Vec<u32> = std::iter::once(items).chain(0..items).collect();
        let abuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&active),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        });
        let layout = pipeline.get_bind_group_layout(0);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: ibuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: obuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: sbuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: abuf.as_entire_binding() },
            ],
        });
        // A check after every dispatch: the batch occupancy of the default sweep's schedule is
        // then 0.854 (f32 0.719), against 0.751 (0.633) with a check every 4 dispatches
        // (scripts/occupancy.py, docs/PERFORMANCE.md).
        let per_check = 1u64;
        let gather = Kernel::new("running_flags", &super::Prelude::new(f64_), &[STATUS_WGSL])
            .constant("STRIDE", st_stride as u32)
            .constant("STATUS_AT", status_at as u32);
        let gather_pipe = self.pipeline(&gather)?;
        let fsize = (items.max(1) as u64) * 4;
        let fbuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: fsize, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let fread = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size: fsize, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let gather_layout = gather_pipe.get_bind_group_layout(0);
        let gather_bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &gather_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: sbuf.as_entire_binding() }, wgpu::BindGroupEntry { binding: 1, resource: fbuf.as_entire_binding() }],
        });
        let mut dispatched = 0u64;
        let mut running = items;
        loop {
            let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            let timer = self.timer(per_check as u32);
            for k in 0..per_check {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: PassTimer::writes(&timer, k as u32) });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(running.div_ceil(64), 1, 1);
            }
            dispatched += per_check;
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
                pass.set_pipeline(&gather_pipe);
                pass.set_bind_group(0, &gather_bind, &[]);
                pass.dispatch_workgroups(items.div_ceil(64), 1, 1);
            }
            PassTimer::resolve(&timer, &mut enc);
            enc.copy_buffer_to_buffer(&fbuf, 0, &fread, 0, fsize);
            self.queue.submit([enc.finish()]);
            let flags = self.read_words(&fread)?;
            self.collect(timer)?;
            active.truncate(1);
            active.extend(flags.iter().take(items as usize).enumerate().filter(|(_, f)| **f != 0).map(|(k, _)| k as u32));
            running = (active.len() - 1) as u32;
            if running == 0 {
                break;
            }
            if dispatched >= max_dispatches {
                return Err(GpuError::Readback(format!("{running} cases still running after {dispatched} dispatches")));
            }
            active[0] = running;
            self.queue.write_buffer(&abuf, 0, bytemuck::cast_slice(&active));
        }
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        enc.copy_buffer_to_buffer(&obuf, 0, &oread, 0, osize);
        self.queue.submit([enc.finish()]);
        read(&oread)
    }
}
