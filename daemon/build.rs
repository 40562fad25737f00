//! Sets `cfg(has_lmp)` when LAMMPS's `lmp` is on PATH, so that the LAMMPS cross-check tests run
//! where it is installed and are reported as ignored (with the reason) where it is not.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(has_lmp)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=PATH");
    let found = std::env::var_os("PATH")
        .is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join("lmp").is_file()));
    if found {
        println!("cargo::rustc-cfg=has_lmp");
    }
}
