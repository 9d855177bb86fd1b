//! Trajectory figures like the paper's qualitative results: the track from
//! above and the vehicle's path coloured by speed, with resets marked.

use anyhow::{anyhow, Result};
use oil_sim::protocol::EpisodeResult;
use oil_sim::track::ConeColour;
use oil_sim::Track;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' `sans-serif`.
pub fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_err() {
            tracing::warn!("embedded font could not be registered; plots will have no text");
        }
    });
}

/// Blue (slow) to red (fast).
pub fn speed_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [(0.0, (49, 54, 149)), (0.35, (69, 117, 180)), (0.55, (116, 196, 118)), (0.75, (254, 224, 64)), (1.0, (215, 48, 39))];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f) as u8;
            return RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    RGBColor(215, 48, 39)
}

/// Draws `result`'s trajectory on `track` into a PNG at `path`.
pub fn plot_trajectory(track: &Track, result: &EpisodeResult, title: &str, path: &Path) -> Result<()> {
    register_font();
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let (line, half_width) = outline(track);
    let (xs, ys) = square_around(&line, 15.0);
    let root = BitMapBackend::new(path, (900, 960)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(900);
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xs, ys)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").light_line_style(WHITE.mix(0.0)).draw().map_err(|e| err(&e))?;
    draw_track(&mut chart, track, &line, half_width).map_err(|e| err(&e))?;
    let vmax = result.trajectory.iter().map(|s| s.speed).fold(1.0f32, f32::max) as f64;
    let at = |s: &oil_sim::protocol::TrajectorySample| (s.position[0] as f64, s.position[1] as f64);
    chart
        .draw_series(result.trajectory.iter().map(|s| Circle::new(at(s), 2, speed_colour(s.speed as f64 / vmax).filled())))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(result.trajectory.iter().filter(|s| s.reset).map(|s| Cross::new(at(s), 6, BLACK.stroke_width(2))))
        .map_err(|e| err(&e))?;
    // Colour bar.
    let bar_w = 600;
    for i in 0..bar_w {
        let x = 150 + i;
        bottom.draw(&Rectangle::new([(x, 10), (x + 1, 30)], speed_colour(i as f64 / bar_w as f64).filled())).map_err(|e| err(&e))?;
    }
    let style = ("sans-serif", 16).into_font();
    bottom.draw(&Text::new("0 m/s", (95, 14), style.clone())).map_err(|e| err(&e))?;
    bottom.draw(&Text::new(format!("{vmax:.1} m/s (x = reset)"), (760, 14), style)).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A marker colour as a plotters colour (alpha kept).
fn colour_of(c: &oil_msgs::std_msgs::ColorRGBA) -> RGBAColor {
    let u = |v: f32| (v.clamp(0.0, 1.0) * 255.0) as u8;
    RGBAColor(u(c.r), u(c.g), u(c.b), c.a.clamp(0.0, 1.0) as f64)
}

/// Draws `scene` (a bag's track markers, path and waypoints, see
/// `commands::bag::markers`) from above into a PNG at `path`, on a dark
/// background as a 3D view shows them.
pub fn plot_markers(scene: &crate::commands::bag::markers::Scene, title: &str, path: &Path) -> Result<()> {
    use oil_msgs::visualization_msgs::{marker_action, marker_type};
    register_font();
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let markers: Vec<_> = scene.track.markers.iter().filter(|m| m.action == marker_action::ADD).collect();
    // Every marker's points (and position) in map, from above: its pose's position and yaw.
    let place = |m: &oil_msgs::visualization_msgs::Marker, x: f64, y: f64| {
        let (_, _, yaw) = m.pose.orientation.to_euler();
        let (s, c) = yaw.sin_cos();
        (m.pose.position.x + c * x - s * y, m.pose.position.y + s * x + c * y)
    };
    let mut extent: Vec<(f64, f64)> = markers.iter().flat_map(|m| m.points.iter().map(|p| place(m, p.x, p.y))).collect();
    extent.extend(markers.iter().map(|m| (m.pose.position.x, m.pose.position.y)));
    extent.extend(scene.path.iter().copied());
    if extent.is_empty() {
        return Err(anyhow!("nothing to draw: the markers have no points"));
    }
    let (xs, ys) = square_around(&extent, 10.0);
    let root = BitMapBackend::new(path, (1000, 1000)).into_drawing_area();
    root.fill(&RGBColor(38, 40, 46)).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20).into_font().color(&RGBColor(230, 230, 230)))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xs, ys)
        .map_err(|e| err(&e))?;
    let axis = ("sans-serif", 13).into_font().color(&RGBColor(200, 200, 200));
    chart
        .configure_mesh()
        .x_desc("x in map (m)")
        .y_desc("y in map (m)")
        .axis_desc_style(axis.clone())
        .label_style(axis)
        .bold_line_style(RGBColor(60, 62, 70))
        .light_line_style(RGBColor(46, 48, 55))
        .draw()
        .map_err(|e| err(&e))?;
    for m in &markers {
        let colour = colour_of(&m.color);
        let pts: Vec<(f64, f64)> = m.points.iter().map(|p| place(m, p.x, p.y)).collect();
        let width = ((m.scale.x * 8.0).round() as u32).clamp(1, 5);
        match m.kind {
            marker_type::LINE_STRIP => {
                chart.draw_series(LineSeries::new(pts, colour.stroke_width(width))).map_err(|e| err(&e))?;
            }
            marker_type::LINE_LIST => {
                for pair in pts.chunks_exact(2) {
                    chart.draw_series(LineSeries::new(pair.to_vec(), colour.stroke_width(width))).map_err(|e| err(&e))?;
                }
            }
            marker_type::CUBE => {
                let (hx, hy) = (m.scale.x * 0.5, m.scale.y * 0.5);
                let corners: Vec<(f64, f64)> = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].iter().map(|(x, y)| place(m, *x, *y)).collect();
                chart.draw_series(std::iter::once(Polygon::new(corners, colour.filled()))).map_err(|e| err(&e))?;
            }
            marker_type::CYLINDER | marker_type::SPHERE => {
                let at = (m.pose.position.x, m.pose.position.y);
                chart.draw_series(std::iter::once(Circle::new(at, 3, colour.filled()))).map_err(|e| err(&e))?;
            }
            marker_type::SPHERE_LIST | marker_type::POINTS | marker_type::CUBE_LIST => {
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, colour.filled()))).map_err(|e| err(&e))?;
            }
            marker_type::TEXT_VIEW_FACING => {
                let style = ("sans-serif", 15).into_font().color(&colour);
                chart
                    .draw_series(std::iter::once(Text::new(m.text.clone(), (m.pose.position.x, m.pose.position.y), style)))
                    .map_err(|e| err(&e))?;
            }
            _ => {}
        }
    }
    chart.draw_series(LineSeries::new(scene.path.clone(), RGBColor(120, 200, 255).mix(0.8).stroke_width(2))).map_err(|e| err(&e))?;
    let truth = colour_of(&oil_nodes::markers::GROUND_TRUTH);
    for frame in &scene.waypoints {
        chart.draw_series(frame.iter().map(|p| Circle::new(*p, 3, truth.filled()))).map_err(|e| err(&e))?;
    }
    let predicted = colour_of(&oil_nodes::markers::PREDICTED);
    for frame in &scene.predicted {
        chart.draw_series(frame.iter().map(|p| Circle::new(*p, 3, predicted.stroke_width(2)))).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The track's line from above (the car's centre line, the UAV's racing
/// line) and the car's half road width (0 for the UAV).
fn outline(track: &Track) -> (Vec<(f64, f64)>, f64) {
    match track {
        Track::Car(c) => (c.centerline().points().iter().map(|p| (p.x as f64, p.y as f64)).collect(), c.width_m as f64 * 0.5),
        Track::Uav(u) => (u.racing_line().points().iter().map(|p| (p.x as f64, p.y as f64)).collect(), 0.0),
    }
}

/// The square that holds `points` with `pad` metres around them: (x range, y range).
fn square_around(points: &[(f64, f64)], pad: f64) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in points {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let span = (x1 - x0).max(y1 - y0) + 2.0 * pad;
    let (cx, cy) = ((x0 + x1) * 0.5, (y0 + y1) * 0.5);
    ((cx - span / 2.0)..(cx + span / 2.0), (cy - span / 2.0)..(cy + span / 2.0))
}

type TopView<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;
type DrawResult = std::result::Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// The road's edges (car), the line, the gates and the cones (UAV).
fn draw_track(chart: &mut TopView<'_, '_>, track: &Track, line: &[(f64, f64)], half_width: f64) -> DrawResult {
    let closed = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        let mut v = pts.to_vec();
        if let Some(f) = pts.first() {
            v.push(*f);
        }
        v
    };
    if half_width > 0.0 {
        let n = line.len();
        for side in [-1.0, 1.0] {
            let edge: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let (a, b) = (line[i], line[(i + 1) % n]);
                    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                    let l = (dx * dx + dy * dy).sqrt().max(1e-9);
                    (a.0 - dy / l * half_width * side, a.1 + dx / l * half_width * side)
                })
                .collect();
            chart.draw_series(LineSeries::new(closed(&edge), BLACK.mix(0.5).stroke_width(1)))?;
        }
    }
    chart.draw_series(LineSeries::new(closed(line), RGBColor(160, 160, 160).stroke_width(1)))?;
    let Track::Uav(u) = track else { return Ok(()) };
    for g in &u.gates {
        let (c, l) = (g.center(), g.lateral_axis() * (g.width_m * 0.5 + 0.15));
        let seg = vec![((c.x - l.x) as f64, (c.y - l.y) as f64), ((c.x + l.x) as f64, (c.y + l.y) as f64)];
        chart.draw_series(LineSeries::new(seg, RGBColor(255, 110, 20).stroke_width(4)))?;
    }
    for cone in &u.cones {
        let colour = match cone.colour {
            ConeColour::Blue => RGBColor(30, 80, 220),
            ConeColour::Yellow => RGBColor(225, 190, 0),
            ConeColour::Orange => RGBColor(250, 100, 20),
        };
        chart.draw_series(std::iter::once(Circle::new((cone.position[0] as f64, cone.position[1] as f64), 2, colour.filled())))?;
    }
    Ok(())
}

/// The learning curve of a run: OIL's learner and chosen-teacher values (when
/// present) and the training loss, against environment steps.
pub fn plot_learning_curve(metrics: &oil_train::Metrics, title: &str, path: &Path) -> Result<()> {
    register_font();
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let rows = &metrics.rows;
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (upper, lower) = root.split_vertically(380);
    let x_max = rows.last().map(|r| r.env_steps).unwrap_or(1).max(1) as f64;
    let values: Vec<(f64, f64, f64)> =
        rows.iter().filter(|r| r.teacher >= 0).map(|r| (r.env_steps as f64, r.learner_value, r.teacher_value)).collect();
    if !values.is_empty() {
        let lo = values.iter().map(|v| v.1.min(v.2)).fold(f64::INFINITY, f64::min).max(-50.0);
        let hi = values.iter().map(|v| v.1.max(v.2)).fold(f64::NEG_INFINITY, f64::max);
        let mut chart = ChartBuilder::on(&upper)
            .caption(format!("{title}: values V from s1"), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, lo..(hi + 1e-6).max(lo + 1.0))
            .map_err(|e| err(&e))?;
        chart.configure_mesh().y_desc("V (clipped at -50)").draw().map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(values.iter().map(|v| (v.0, v.2.max(lo))), RGBColor(200, 120, 20)))
            .map_err(|e| err(&e))?
            .label("chosen teacher t*")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(200, 120, 20)));
        chart
            .draw_series(LineSeries::new(values.iter().map(|v| (v.0, v.1.max(lo))), RGBColor(30, 90, 200)))
            .map_err(|e| err(&e))?
            .label("learner")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(30, 90, 200)));
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| err(&e))?;
    }
    let losses: Vec<(f64, f64)> =
        rows.iter().filter(|r| r.loss.is_finite() && r.loss > 0.0).map(|r| (r.env_steps as f64, r.loss as f64)).collect();
    let l_max = losses.iter().map(|l| l.1).fold(1e-6, f64::max);
    let mut chart = ChartBuilder::on(&lower)
        .caption("training loss (MSE)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, 0.0..l_max * 1.05)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().x_desc("environment steps").draw().map_err(|e| err(&e))?;
    chart.draw_series(LineSeries::new(losses, RGBColor(60, 60, 60))).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Training and test loss per epoch against training time.
pub fn plot_loss_curve(curve: &[(f64, f64, Option<f64>)], title: &str, path: &Path) -> Result<()> {
    register_font();
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let x_max = curve.last().map(|c| c.0).unwrap_or(1.0).max(1e-6);
    let y_max = curve.iter().map(|c| c.1.max(c.2.unwrap_or(0.0))).fold(1e-6, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: loss (MSE, m^2)"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max * 1.02, 0.0..y_max * 1.05)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().x_desc("training time (s)").draw().map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(curve.iter().map(|c| (c.0, c.1)), RGBColor(30, 90, 200)))
        .map_err(|e| err(&e))?
        .label("training")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(30, 90, 200)));
    let test: Vec<(f64, f64)> = curve.iter().filter_map(|c| c.2.map(|t| (c.0, t))).collect();
    if !test.is_empty() {
        chart
            .draw_series(LineSeries::new(test, RGBColor(200, 120, 20)))
            .map_err(|e| err(&e))?
            .label("test tracks")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(200, 120, 20)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// `oil bench loss`: the share of control cycles answered (upper) and the
/// first lap's time (lower) against the loss, a line per driver and QoS.
pub fn plot_loss_sweep(rows: &[crate::commands::bench_loss::LossRow], path: &Path) -> Result<()> {
    register_font();
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (upper, lower) = root.split_vertically(350);
    let mut series: Vec<(String, Vec<&crate::commands::bench_loss::LossRow>)> = Vec::new();
    for r in rows {
        let key = format!("{} ({})", r.driver, r.qos);
        match series.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => series.push((key, vec![r])),
        }
    }
    let x_max = rows.iter().map(|r| r.loss_percent).max().unwrap_or(1).max(1) as f64;
    let colours = [RGBColor(30, 90, 200), RGBColor(200, 120, 20), RGBColor(40, 150, 60), RGBColor(180, 40, 40), RGBColor(120, 60, 160)];
    let mut chart = ChartBuilder::on(&upper)
        .caption("control cycles answered by their own frame's command", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max * 1.02, 0.0..100.5)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().y_desc("answered (%)").draw().map_err(|e| err(&e))?;
    for (i, (name, rs)) in series.iter().enumerate() {
        let c = colours[i % colours.len()];
        chart
            .draw_series(LineSeries::new(rs.iter().map(|r| (r.loss_percent as f64, r.answered_share * 100.0)), c.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
        chart
            .draw_series(rs.iter().map(|r| Circle::new((r.loss_percent as f64, r.answered_share * 100.0), 3, c.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    let laps: Vec<f64> = rows.iter().filter_map(|r| r.lap_time_s).collect();
    let (lo, hi) = (laps.iter().copied().fold(f64::INFINITY, f64::min), laps.iter().copied().fold(0.0, f64::max));
    let (lo, hi) = if laps.is_empty() { (0.0, 1.0) } else { ((lo - 2.0).max(0.0), hi + 2.0) };
    let mut chart = ChartBuilder::on(&lower)
        .caption("first lap time (no lap: not drawn)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max * 1.02, lo..hi)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().x_desc("UDP datagrams dropped on receipt (%)").y_desc("lap time (s)").draw().map_err(|e| err(&e))?;
    for (i, (_, rs)) in series.iter().enumerate() {
        let c = colours[i % colours.len()];
        let pts: Vec<(f64, f64)> = rs.iter().filter_map(|r| Some((r.loss_percent as f64, r.lap_time_s?))).collect();
        chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2))).map_err(|e| err(&e))?;
        chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled()))).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
