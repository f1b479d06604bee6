//! Compiles the C-variadic FMI logger callback (`src/logger.c`): stable Rust cannot
//! define a variadic function, so the printf formatting happens in C.

fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("cosim_fmi2_logger");
}
