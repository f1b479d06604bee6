//! Writes `fmu-controller/src/cert_defaults.rs` to stdout (see `rise_certificate::defaults`):
//! `cargo run -p rise-certificate --bin cert-defaults > fmu-controller/src/cert_defaults.rs`.

fn main() {
    let d = rise_certificate::defaults::controller_defaults();
    print!("{}", rise_certificate::defaults::rust_source(&d));
}
