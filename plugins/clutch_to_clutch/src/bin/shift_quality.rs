//! `shift-quality SCENE...`: runs each scene with this crate's strategies registered and prints
//! the shift-quality table of every shift (Markdown).

use shiftlab_clutch_to_clutch::{quality, registry};
use std::process::ExitCode;

fn main() -> ExitCode {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: shift-quality SCENE...");
        return ExitCode::FAILURE;
    }
    let reg = registry();
    for f in files {
        let (scene, built) = match shiftlab::scene::load_file(std::path::Path::new(&f)) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        match quality::run(&scene, built, &reg) {
            Ok((result, shifts)) => {
                println!("{}", quality::markdown(&scene.name, &shifts));
                println!(
                    "{}: run energy residual {:.1e}{}\n",
                    scene.name,
                    result.energy.relative_residual,
                    result
                        .error
                        .map_or(String::new(), |e| format!("; stopped: {e}"))
                );
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
