//! docs/CLUSTER.md's Slurm recipe on a real (one-node) Slurm cluster: scripts/slurm-local.sh
//! starts munge, slurmctld and slurmd on this machine; the sbatch script is read from the
//! document itself; a robot sweep and a command-model sweep each run as a 3-task job array
//! (`sbatch --array=1-3 --wait`), are merged by a dependent job as the document says, and must
//! equal a single run byte for byte.
//!
//! Skips (saying so) where Slurm is not installed or this is not root, unless
//! SOFTSWEEP_REQUIRE_SLURM=1 (CI sets it; .ci/run installs the packages).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Why Slurm cannot run here, if it cannot.
fn missing() -> Option<String> {
    for b in ["sbatch", "slurmctld", "slurmd", "munged", "sinfo"] {
        let found = std::env::var_os("PATH").map(|p| std::env::split_paths(&p).chain([PathBuf::from("/usr/sbin")]).any(|d| d.join(b).is_file())).unwrap_or(false);
        if !found {
            return Some(format!("`{b}` is not installed (Debian: slurmctld slurmd slurm-client munge)"));
        }
    }
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Some("the daemons of a local cluster need root".into());
    }
    None
}

/// The cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
    conf: String,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let out = Command::new(root().join("scripts/slurm-local.sh")).arg("start").arg(dir).output().unwrap();
        assert!(out.status.success(), "slurm-local.sh start: {}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        Cluster { dir: dir.to_path_buf(), conf: String::from_utf8_lossy(&out.stdout).trim().to_string() }
    }
    fn cmd(&self, prog: &str, cwd: &Path) -> Command {
        let mut c = Command::new(prog);
        let bin_dir = Path::new(common::bin()).parent().unwrap().to_path_buf();
        let path = std::env::join_paths(std::iter::once(bin_dir).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()))).unwrap();
        c.env("SLURM_CONF", &self.conf).env("PATH", path).current_dir(cwd);
        c
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(root().join("scripts/slurm-local.sh")).arg("stop").arg(&self.dir).status();
    }
}

/// The `sh` block after `<!-- tested: sweep.sbatch -->` in docs/CLUSTER.md.
fn recipe() -> String {
    let doc = std::fs::read_to_string(root().join("docs/CLUSTER.md")).unwrap();
    let at = doc.find("<!-- tested: sweep.sbatch -->").expect("docs/CLUSTER.md marks its tested sbatch script");
    let rest = &doc[at..];
    let start = rest.find("```sh\n").expect("an sh block") + 6;
    let end = rest[start..].find("```").unwrap();
    rest[start..start + end].to_string()
}

fn run_ok(mut c: Command, cwd: &Path, what: &str) -> String {
    let out = c.output().unwrap();
    if !out.status.success() {
        // The jobs' own output files say why.
        let logs: String = std::fs::read_dir(cwd)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
            .map(|e| format!("--- {}:\n{}", e.file_name().to_string_lossy(), std::fs::read_to_string(e.path()).unwrap_or_default()))
            .collect();
        panic!("{what}: {}{}\n{logs}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    }
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn the_slurm_recipe_of_docs_cluster_md_merges_to_a_single_run() {
    if let Some(why) = missing() {
        assert!(std::env::var("SOFTSWEEP_REQUIRE_SLURM").map(|v| v != "1").unwrap_or(true), "SOFTSWEEP_REQUIRE_SLURM=1 but {why}");
        eprintln!("SKIP: {why}");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let cluster = Cluster::start(&tmp.path().join("slurm"));
    let script = tmp.path().join("sweep.sbatch");
    std::fs::write(&script, recipe()).unwrap();
    let standin = root().join("tests/fixtures/command/standin.py");
    let command_scene = format!(
        "model = \"command\"\nname = \"cluster-command\"\n[command]\nrun = [\"python3\", \"{}\", \"{{parameters}}\", \"{{results}}\"]\njobs = 1\n\
         [[command.parameters]]\nname = \"x\"\n[[command.parameters]]\nname = \"y\"\n\
         [[command.responses]]\nname = \"f\"\n[[command.responses]]\nname = \"g\"\n[[command.responses]]\nname = \"h\"\n\
         [sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [0.5, 1.5]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [0.0, 1.0, 2.0, 3.0]\n",
        standin.display()
    );
    for (name, text) in [("robot", common::small_scene("cluster-robot", "")), ("command", command_scene)] {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("scene.toml"), &text).unwrap();
        let mut single = cluster.cmd(common::bin(), &d);
        single.args(["run", "scene.toml", "--out", "single", "-q"]);
        run_ok(single, &d, "the single run");
        // The job array, as docs/CLUSTER.md submits it (one CPU per task on this small node).
        let mut sb = cluster.cmd("sbatch", &d);
        sb.args(["--parsable", "--wait", "--array=1-3", "--cpus-per-task=1"]).arg(&script).arg("scene.toml");
        let job = run_ok(sb, &d, &format!("{name}: sbatch --array=1-3"));
        let job = job.split(';').next().unwrap().to_string();
        for k in 1..=3 {
            assert!(d.join(format!("parts/{k}/part.json")).exists(), "{name}: shard {k} of job {job} wrote its part");
        }
        let mut merge = cluster.cmd("sbatch", &d);
        merge.args(["--parsable", "--wait", &format!("--dependency=afterok:{job}"), "--wrap", "softsweep merge parts/* --out merged"]);
        run_ok(merge, &d, &format!("{name}: the merge job"));
        // Every output file but summary.json (its timing fields differ) and report.html (it
        // names the command that made it, run or merge, and its times) is the same.
        let files = |dir: &str| -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(d.join(dir)).unwrap().filter_map(|e| e.ok()).filter(|e| e.path().is_file()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n != "summary.json" && n != "report.html").collect();
            v.sort();
            v
        };
        assert_eq!(files("merged"), files("single"), "{name}: the same output files");
        assert!(files("single").contains(&"results.csv".to_string()));
        for f in files("single") {
            assert_eq!(std::fs::read(d.join("merged").join(&f)).unwrap(), std::fs::read(d.join("single").join(&f)).unwrap(), "{name}: merged {f} equals the single run's");
        }
    }
}
