//! Writes `fmu-controller/src/cert_defaults.rs` to stdout (see `certificate::defaults`):
//! `cargo run -p certificate --bin cert-defaults > fmu-controller/src/cert_defaults.rs`;
//! with `--chains`, `fmu-controller/src/cert_defaults_n.rs` (the controllers of 2 and 4..=10 joints):
//! `cargo run -p certificate --bin cert-defaults -- --chains > fmu-controller/src/cert_defaults_n.rs`.

fn main() {
    use certificate::defaults::*;
    match std::env::args().nth(1).as_deref() {
        None => print!("{}", rust_source(&controller_defaults())),
        Some("--chains") => print!("{}", chains_rust_source()),
        Some(other) => {
            eprintln!("cert-defaults: unknown argument `{other}` (none, or --chains)");
            std::process::exit(2);
        }
    }
}
