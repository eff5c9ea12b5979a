//! softsweep command line. Only this file prints errors and sets the exit code.

fn main() {
    if let Err(e) = softsweep::cli::main() {
        eprintln!("softsweep: error: {e}");
        std::process::exit(e.exit_code());
    }
}
