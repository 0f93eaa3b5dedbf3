//! mirrorball: environment mapping from the command line.

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

mod alloc;
mod common;
mod compare;
mod convert;
mod demo;
mod demo_balls;
mod demo_room;
mod figure;
mod info;
mod prefilter;
mod preset;
mod probe;
mod progress;
mod render;
mod scene_input;
mod shell;
mod view;

/// Environment mapping: convert, inspect and render environment maps.
///
/// Conventions: world space is right-handed with +Y up; the default camera looks down -Z.
/// Lat-long maps have -Z at their centre and +X at u = 0.75; cube faces follow the
/// OpenGL/Vulkan/KTX face table (posx negx posy negy posz negz) with no flips; sphere maps are
/// GL_SPHERE_MAP mirror balls, upright. Every input may be `builtin:sky`, `builtin:smooth` or
/// `builtin:grid` instead of a file.
#[derive(Parser, Debug)]
#[command(name = "mirrorball", version, about, long_about)]
struct Cli {
    /// Print nothing but errors (no progress bars).
    #[arg(long, short, global = true)]
    quiet: bool,
    /// The most memory a command may take, in bytes or with a unit (512M, 4G, 1.5GiB): every
    /// large buffer (decoded images, made maps, rendered frames, meshes) is checked against it
    /// before it is allocated.
    #[arg(long, global = true, value_name = "BYTES", default_value = "4G",
          value_parser = mirrorball_core::memory::parse_bytes)]
    max_memory: u64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Convert an environment map to another projection, layout, size or format.
    Convert(convert::Args),
    /// Print an environment map's size, layout and texel statistics.
    Info(info::Args),
    /// Render reflective objects, environment mapped or ray traced (no arguments: a mirror
    /// teapot in the built-in sky, written to render.png).
    Render(Box<render::Args>),
    /// Prefilter for image-based lighting: GGX specular levels, irradiance, SH9, DFG table.
    Prefilter(Box<prefilter::Args>),
    /// Ray trace an environment map from a point in a scene (any projection).
    Probe(Box<probe::Args>),
    /// Environment mapped against ray traced: renders, comparisons and an index.html.
    Demo(demo::Args),
    /// Compare two images: error statistics, FLIP and a heat-map figure.
    Compare(compare::Args),
    /// Open a window: turn the object, switch the mapping, watch the reflection (GPU).
    View(Box<view::Args>),
    /// Print a shell's completion script (bash, zsh, fish, elvish, powershell).
    Completions(shell::CompletionsArgs),
    /// Print the manual page, or write one for each command into a folder.
    Man(shell::ManArgs),
}

/// On a machine with no Wayland session (no `WAYLAND_DISPLAY`, no `XDG_RUNTIME_DIR`), the
/// Wayland client library that the Vulkan driver's window-system support probes prints
/// "error: XDG_RUNTIME_DIR is invalid or not set" for every GPU opened, though nothing is
/// wrong: a headless run has no Wayland to connect to. Naming a runtime folder that does not
/// exist lets the probe fail quietly; X11, headless GPU use and a real Wayland session are
/// untouched. Called first, before any thread starts.
fn quiet_headless_wayland() {
    if cfg!(unix)
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && std::env::var_os("XDG_RUNTIME_DIR").is_none()
    {
        std::env::set_var("XDG_RUNTIME_DIR", "/nonexistent/mirrorball-no-wayland");
    }
}

fn main() -> ExitCode {
    alloc::tune();
    quiet_headless_wayland();
    let cli = Cli::parse();
    mirrorball_core::memory::set_max_memory(cli.max_memory);
    let result = match cli.command {
        Command::Convert(a) => convert::run(a, cli.quiet),
        Command::Info(a) => info::run(a),
        Command::Render(a) => render::run(*a, cli.quiet),
        Command::Probe(a) => probe::run(*a, cli.quiet),
        Command::Prefilter(a) => prefilter::run(*a, cli.quiet),
        Command::Demo(a) => demo::run(a, cli.quiet),
        Command::Compare(a) => compare::run(a, cli.quiet),
        Command::View(a) => view::run(*a, cli.quiet),
        Command::Completions(a) => shell::completions(a, Cli::command()),
        Command::Man(a) => shell::man(a, Cli::command(), cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => common::report(&e),
    }
}
