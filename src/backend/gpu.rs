//! GPU adapters and the wgpu context. Provides adapter discovery (`softsweep devices`) and the
//! first kernel, the robot right-hand side for a batch of states (shaders/robot_rhs.wgsl),
//! checked against the CPU reference; the integrator kernels come with issue 3.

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
    /// Mapping the result buffer failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
}

/// A wgpu device and queue, created once and reused.
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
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
        let name = adapter.get_info().name;
        let dd = wgpu::DeviceDescriptor {
            label: Some("softsweep"),
            required_features: if f64 { wgpu::Features::SHADER_F64 } else { wgpu::Features::empty() },
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&dd)).map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(GpuContext { device, queue, adapter: name, f64 })
    }

    /// f(x) of the robot for every state in `states` (N values each, scaled as the model's
    /// x = V - 1), in f32 or f64 on the GPU.
    pub fn robot_rhs(&self, params: &[f64], n: usize, order: usize, law: u8, states: &[f64], f64_: bool) -> Result<Vec<f64>, GpuError> {
        if f64_ && !self.f64 {
            return Err(GpuError::NoF64(self.adapter.clone()));
        }
        let src = include_str!("../../shaders/robot_rhs.wgsl")
            .replace("REAL", if f64_ { "f64" } else { "f32" })
            .replace("N_SEG", &n.to_string())
            .replace("ORDER", &order.to_string())
            .replace("LAW", &law.to_string());
        let bytes = |v: &[f64]| -> Vec<u8> {
            if f64_ {
                bytemuck::cast_slice(v).to_vec()
            } else {
                let f: Vec<f32> = v.iter().map(|x| *x as f32).collect();
                bytemuck::cast_slice(&f).to_vec()
            }
        };
        let dev = &self.device;
        let scope = dev.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("robot_rhs"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("robot_rhs"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(e.to_string()));
        }
        use wgpu::util::DeviceExt;
        let pbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &bytes(params), usage: wgpu::BufferUsages::STORAGE });
        let sbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: &bytes(states), usage: wgpu::BufferUsages::STORAGE });
        let size = (states.len() * if f64_ { 8 } else { 4 }) as u64;
        let obuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let rbuf = dev.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let layout = pipeline.get_bind_group_layout(0);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: pbuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: sbuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: obuf.as_entire_binding() },
            ],
        });
        let items = (states.len() / n) as u32;
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(items.div_ceil(64), 1, 1);
        }
        enc.copy_buffer_to_buffer(&obuf, 0, &rbuf, 0, size);
        self.queue.submit([enc.finish()]);
        let slice = rbuf.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        dev.poll(wgpu::PollType::Wait { submission_index: None, timeout: None }).map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
        let view = slice.get_mapped_range().map_err(|e| GpuError::Readback(format!("{e:?}")))?;
        let out: Vec<f64> = if f64_ {
            bytemuck::cast_slice::<u8, f64>(&view).to_vec()
        } else {
            bytemuck::cast_slice::<u8, f32>(&view).iter().map(|x| *x as f64).collect()
        };
        Ok(out)
    }
}
