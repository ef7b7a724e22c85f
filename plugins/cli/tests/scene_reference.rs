//! `docs/scene_kinds.md` is generated from the kinds the `shiftlab` binary registers; this test
//! fails when the committed file differs from what the code generates now, and rewrites it when
//! `SHIFTLAB_WRITE_DOCS=1` is set.

use std::path::Path;

#[test]
fn the_generated_scene_reference_is_current() {
    let app = shiftlab_cli::app();
    let text = shiftlab::scene::reference::markdown(app.kinds());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scene_kinds.md");
    if std::env::var_os("SHIFTLAB_WRITE_DOCS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == text,
        "{} is out of date: rerun with SHIFTLAB_WRITE_DOCS=1",
        path.display()
    );
    // Every plugin's kinds are in it.
    for kind in [
        "`BandBrake`",
        "`ClutchToClutch`",
        "`LockupSlipControl`",
        "`SecondOrderLag`",
    ] {
        assert!(text.contains(&format!("### {kind}")), "{kind}");
    }
}
