//! README's opening promise: its first command's output, as printed there, is what the
//! tool prints.

use crate::common;

#[test]
fn the_readme_shows_the_first_commands_real_output() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let first = readme.find("```sh\n").expect("a shell block") + "```sh\n".len();
    let command = readme[first..].lines().next().unwrap();
    assert_eq!(command, "cargo run --release -- min-damping problems/min-damping.toml");
    let shown_at = readme.find("```text\n").expect("the output block") + "```text\n".len();
    let shown = &readme[shown_at..shown_at + readme[shown_at..].find("```").unwrap()];
    let out = common::stickslip()
        .arg("min-damping")
        .arg(common::problem("min-damping.toml"))
        .assert()
        .success();
    assert_eq!(String::from_utf8_lossy(&out.get_output().stdout), shown);
}
