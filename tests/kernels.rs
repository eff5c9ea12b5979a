//! The GPU kernels' specialisation, checked without a device (naga, as wgpu compiles them):
//! every specialisation of every kernel parses, validates and survives the override pass; the
//! `override`s a kernel declares are exactly the constants the host supplies; every field of
//! the layouts the host declares is used by the kernel's WGSL; no text-substitution
//! placeholder or hand-written offset is left in the WGSL files; and the FREE uniform block has
//! the same layout in Rust and WGSL.

mod common;
use softsweep::gpu::{Kernel, Layout};
use softsweep::models::free::gpu as free_gpu;
use softsweep::models::robot::gpu::{self as robot_gpu, BatchKey};
use std::collections::BTreeSet;

/// Parse, validate and process the overrides of a kernel as wgpu does; returns the names of
/// the overrides it declares.
fn compile(k: &Kernel) -> BTreeSet<String> {
    let module = naga::front::wgsl::parse_str(&k.source).unwrap_or_else(|e| panic!("{}: {}", k.label, e.emit_to_string(&k.source)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", k.label));
    let mut pc = naga::back::PipelineConstants::default();
    for (n, v) in &k.constants {
        pc.insert(n.to_string(), *v);
    }
    naga::back::pipeline_constants::process_overrides(&module, &info, Some((naga::ShaderStage::Compute, "main")), &pc)
        .unwrap_or_else(|e| panic!("{}: the override pass fails: {e}", k.label));
    module.overrides.iter().map(|(_, o)| o.name.clone().expect("named override")).collect()
}

fn supplied(k: &Kernel) -> BTreeSet<String> {
    k.constants.iter().map(|(n, _)| n.to_string()).collect()
}

/// Every field constant of `l` (and its stride, for a per-case record) appears in `wgsl` (the
/// kernel's files, not the prelude).
fn layout_used(l: &Layout, wgsl: &str, what: &str) {
    let mut names = l.constant_names();
    if let Some(first) = names.first() {
        let prefix = first.split('_').next().unwrap().to_string();
        if prefix != "TAB" && !(prefix == "IN" && what.starts_with("rhs")) {
            names.push(format!("{prefix}_STRIDE"));
        }
    }
    for name in names {
        let used = wgsl.match_indices(&name).any(|(i, _)| !wgsl[i + name.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_'));
        assert!(used, "{what}: layout field {name} is declared in Rust but not used by the kernel");
    }
}

fn keys() -> Vec<BatchKey> {
    [(1, 1, 2, 0, false), (3, 4, 2, 1, false), (8, 8, 4, 2, false), (2, 3, 4, 0, false), (3, 4, 2, 0, true), (8, 8, 4, 0, true)]
        .into_iter()
        .map(|(n, order, pieces, law, wide)| BatchKey { n, order, law, pieces, roles: [0, (n - 1).min(1), n - 1], min_cycles: 2, wide, warp: true })
        .collect()
}

#[test]
fn every_robot_kernel_specialisation_compiles_with_exactly_its_overrides() {
    for key in keys() {
        // The wide form is f32 only (its split masks f32 bits).
        for f64_ in [false, true].into_iter().filter(|f| !(key.wide && *f)) {
            for method in softsweep::ode::MethodKind::ALL.into_iter().filter(|m| *m != softsweep::ode::MethodKind::Rodas3) {
                let k = robot_gpu::kernel(&key, method, f64_);
                assert_eq!(compile(&k), supplied(&k), "{} {key:?} method {method:?} f64 {f64_}", k.label);
            }
            let k = robot_gpu::rhs_kernel(key.n, key.order, key.law, f64_);
            assert_eq!(compile(&k), supplied(&k), "rhs {key:?}");
        }
    }
}

#[test]
fn every_free_kernel_specialisation_compiles_with_exactly_its_overrides() {
    for spiral in [false, true] {
        for f64_ in [false, true] {
            let k = free_gpu::kernel(spiral, f64_);
            assert_eq!(compile(&k), supplied(&k));
        }
    }
}

#[test]
fn the_kernels_use_every_field_the_host_declares() {
    let key = keys()[1];
    let rk4 = format!("{}{}{}", robot_gpu::RK4_WGSL, robot_gpu::COMMON_WGSL, robot_gpu::DIFFS_WGSL);
    let adaptive = format!("{}{}{}", robot_gpu::ADAPTIVE_WGSL, robot_gpu::COMMON_WGSL, robot_gpu::DIFFS_WGSL);
    let rhs = format!("{}{}", robot_gpu::RHS_WGSL, robot_gpu::COMMON_WGSL);
    layout_used(&robot_gpu::rk4_input(&key), &rk4, "rk4 input");
    layout_used(&robot_gpu::output_layout(key.n, false), &rk4, "rk4 output");
    layout_used(&robot_gpu::rk4_state(key.n), &rk4, "rk4 state");
    // RK4 steps in t: its pieces have no `warped` flag.
    layout_used(&robot_gpu::piece_layout(&BatchKey { warp: false, ..key }), &rk4, "rk4 pieces");
    layout_used(&robot_gpu::adaptive_input(&key), &adaptive, "adaptive input");
    layout_used(&robot_gpu::output_layout(key.n, true), &adaptive, "adaptive output");
    layout_used(&robot_gpu::adaptive_state(key.n), &adaptive, "adaptive state");
    layout_used(&robot_gpu::piece_layout(&key), &adaptive, "adaptive pieces");
    // The wide pieces' expansion fields, in both kernels.
    let wide = keys()[4];
    assert!(wide.wide);
    for (main, warp) in [(robot_gpu::RK4_WGSL, false), (robot_gpu::ADAPTIVE_WGSL, true)] {
        let text = format!("{main}{}{}", robot_gpu::COMMON_WGSL, robot_gpu::DIFFS_WIDE_WGSL);
        layout_used(&robot_gpu::piece_layout(&BatchKey { warp, ..wide }), &text, "wide pieces");
    }
    layout_used(&robot_gpu::rhs_input(key.n, key.order), &rhs, "rhs input");
    layout_used(&free_gpu::table_layout(), free_gpu::FREE_WGSL, "free table");
    layout_used(&free_gpu::output_layout(), free_gpu::FREE_WGSL, "free output");
}

#[test]
fn no_placeholder_or_hand_written_offset_is_left_in_the_wgsl() {
    let files = [
        ("robot/common.wgsl", robot_gpu::COMMON_WGSL),
        ("robot/rk4.wgsl", robot_gpu::RK4_WGSL),
        ("robot/adaptive.wgsl", robot_gpu::ADAPTIVE_WGSL),
        ("robot/rhs.wgsl", robot_gpu::RHS_WGSL),
        ("robot/diffs.wgsl", robot_gpu::DIFFS_WGSL),
        ("robot/diffs_wide.wgsl", robot_gpu::DIFFS_WIDE_WGSL),
        ("free/free.wgsl", free_gpu::FREE_WGSL),
    ];
    for (name, text) in files {
        for (ln, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            assert!(!code.contains("__"), "{name}:{}: a text placeholder: {line}", ln + 1);
            // Old-style substitution tokens (N_SEGu, LAWu, ...): an upper-case word ending in u.
            for w in code.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                let upper = w.len() > 2 && w[..w.len() - 1].chars().all(|c| c.is_ascii_uppercase() || c == '_' || c.is_ascii_digit()) && w.chars().next().unwrap().is_ascii_uppercase();
                assert!(!(upper && w.ends_with('u')), "{name}:{}: a substitution token `{w}`: {line}", ln + 1);
            }
            // Offsets into per-case records come from the layouts, never from numbers.
            for pat in ["[sb + ", "[ob + ", "prm(", "params[", "tab["] {
                for (i, _) in code.match_indices(pat) {
                    let after = &code[i + pat.len()..];
                    assert!(!after.starts_with(|c: char| c.is_ascii_digit()), "{name}:{}: a hand-written offset: {line}", ln + 1);
                    assert!(!after.starts_with("N ") && !after.starts_with("2u * N") && !after.starts_with("i)"), "{name}:{}: an offset computed by hand: {line}", ln + 1);
                }
            }
        }
    }
}

#[test]
fn free_uniform_matches_the_wgsl_struct() {
    use free_gpu::FreeUniform;
    let module = naga::front::wgsl::parse_str(&free_gpu::kernel(true, false).source).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (h, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("FreeUniform")).expect("struct FreeUniform");
    assert_eq!(layouter[h].size as usize, std::mem::size_of::<FreeUniform>());
    let naga::TypeInner::Struct { members, .. } = &ty.inner else { panic!("not a struct") };
    let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
    let u = FreeUniform::default();
    let base = &u as *const _ as usize;
    let rust = [&u.base as *const _ as usize, &u.count as *const _ as usize, &u.list as *const _ as usize, &u.pad as *const _ as usize, u.len.as_ptr() as usize, u.stride.as_ptr() as usize, u.off.as_ptr() as usize];
    assert_eq!(rust.map(|p| (p - base) as u32).to_vec(), offsets);
}
