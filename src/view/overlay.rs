//! The local probes' proxies drawn over the picture as wireframes (W): each box's twelve edges
//! and each sphere's three great circles in yellow, an influence box that is not the proxy's
//! in cyan, projected with the view's camera and clipped at the near plane (the camera is
//! usually inside the room).

use glam::{Vec3, Vec4Swizzles};
use mirrorball_scene::{Camera, LocalProbe, Proxy};

/// A segment in world space and its colour.
pub(super) type Segment = (Vec3, Vec3, egui::Color32);

fn box_edges(min: Vec3, max: Vec3, colour: egui::Color32, out: &mut Vec<Segment>) {
    let corner = |k: u32| {
        Vec3::new(
            if k & 1 == 0 { min.x } else { max.x },
            if k & 2 == 0 { min.y } else { max.y },
            if k & 4 == 0 { min.z } else { max.z },
        )
    };
    for a in 0..8u32 {
        for bit in [1, 2, 4] {
            if a & bit == 0 {
                out.push((corner(a), corner(a | bit), colour));
            }
        }
    }
}

/// The wireframes of `probes`' proxies and influence boxes.
pub(super) fn segments(probes: &[LocalProbe]) -> Vec<Segment> {
    let proxy = egui::Color32::from_rgb(255, 220, 60);
    let influence = egui::Color32::from_rgb(80, 220, 255);
    let mut out = Vec::new();
    for p in probes {
        match p.proxy {
            Proxy::Box { min, max } => box_edges(min, max, proxy, &mut out),
            Proxy::Sphere { centre, radius } => {
                let n = 48;
                for (u, v) in [(Vec3::X, Vec3::Y), (Vec3::X, Vec3::Z), (Vec3::Y, Vec3::Z)] {
                    let at = |k: u32| {
                        let a = std::f32::consts::TAU * k as f32 / n as f32;
                        centre + radius * (u * a.cos() + v * a.sin())
                    };
                    out.extend((0..n).map(|k| (at(k), at(k + 1), proxy)));
                }
            }
        }
        if p.influence != p.proxy.bounds() {
            box_edges(p.influence.0, p.influence.1, influence, &mut out);
        }
    }
    out
}

/// Paints `segments` seen by `camera` over the whole screen of `ctx`.
pub(super) fn paint(ctx: &egui::Context, camera: &Camera, segments: &[Segment]) {
    if segments.is_empty() {
        return;
    }
    let screen = ctx.content_rect();
    let view = camera.view_matrix();
    let tan = (camera.fov_y_deg.to_radians() / 2.0).tan();
    let aspect = screen.width() / screen.height().max(1.0);
    let near = 1e-3;
    let to_screen = |p: Vec3| {
        let x = p.x / (-p.z * tan * aspect);
        let y = p.y / (-p.z * tan);
        egui::pos2(
            screen.left() + (x + 1.0) / 2.0 * screen.width(),
            screen.top() + (1.0 - y) / 2.0 * screen.height(),
        )
    };
    let painter = ctx.layer_painter(egui::LayerId::background());
    for &(a, b, colour) in segments {
        let (mut a, mut b) = ((view * a.extend(1.0)).xyz(), (view * b.extend(1.0)).xyz());
        // keep the part in front of the near plane (view space looks down -z)
        if a.z > -near && b.z > -near {
            continue;
        }
        if a.z > -near {
            a = b + (a - b) * ((-near - b.z) / (a.z - b.z));
        } else if b.z > -near {
            b = a + (b - a) * ((-near - a.z) / (b.z - a.z));
        }
        painter.line_segment([to_screen(a), to_screen(b)], egui::Stroke::new(1.5, colour));
    }
}
