// The BC6H encoder (intel_tex_2's prebuilt ISPC kernels) needs the C++ runtime at link time.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let bc6h = std::env::var_os("CARGO_FEATURE_BC6H").is_some();
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if bc6h && (os == "linux" || os == "android" || os == "freebsd") {
        println!("cargo:rustc-link-lib=stdc++");
    } else if bc6h && os == "macos" {
        println!("cargo:rustc-link-lib=c++");
    }
}
