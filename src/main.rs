//! The `rotorsweep` command line: a thin layer over the library that maps
//! every outcome to a documented exit code (docs/interface.md).
mod cli;

fn main() {
    std::process::exit(cli::main());
}
