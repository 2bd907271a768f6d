//! Benchmarks: linear (placeholder until the module lands).
fn main() {
    divan::main();
}
