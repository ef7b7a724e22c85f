//! `shiftlab`: the core composed with every plugin of this repository ([`shiftlab_cli::app`]),
//! so that every scene in `scenes/` and `plugins/*/scenes/` runs from one binary. The core itself
//! names no plugin; this crate is the composition (delete `plugins/` and the core builds and tests
//! on its own, its CLI reachable from any crate through `shiftlab::cli::main`).

fn main() -> std::process::ExitCode {
    shiftlab::cli::main(shiftlab_cli::app())
}
