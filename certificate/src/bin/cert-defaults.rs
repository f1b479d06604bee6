//! Writes `fmu-controller/src/cert_defaults.rs` to stdout (see `certificate::defaults`):
//! `cargo run -p certificate --bin cert-defaults > fmu-controller/src/cert_defaults.rs`.

fn main() {
    let d = certificate::defaults::controller_defaults();
    print!("{}", certificate::defaults::rust_source(&d));
}
