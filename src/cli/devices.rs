//! `softsweep devices`.

use crate::error::Error;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let list = crate::gpu::list_adapters();
    if a.json {
        say!("{}", serde_json::to_string_pretty(&list).unwrap_or_default());
    } else if list.is_empty() {
        say!("no GPU adapter found (on Linux without a GPU: apt-get install mesa-vulkan-drivers libvulkan1)");
    } else {
        for d in &list {
            say!(
                "{} [{} {}] f64: {} | max storage binding {} MiB, max buffer {} MiB, {} workgroups/dim, {} invocations/workgroup | driver {}",
                d.name, d.device_type, d.backend, if d.shader_f64 { "yes" } else { "no" },
                d.max_storage_binding >> 20, d.max_buffer >> 20, d.max_workgroups_per_dim, d.max_invocations_per_workgroup, d.driver
            );
        }
    }
    Ok(())
}
