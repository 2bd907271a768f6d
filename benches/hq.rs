//! Benchmarks: hq (placeholder until the module lands).
fn main() {
    divan::main();
}
