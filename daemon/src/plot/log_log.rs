//! Log–log line plots with a legend panel (the verification suite's work–precision and
//! statistics plots).

use super::LINE_COLOURS;

/// One line of a log–log plot: its legend, its marker kind (0, 1, 2, cycling) and its points.
pub type LogLogLine = (String, usize, Vec<(f64, f64)>);

/// A log–log plot of `lines` as an SVG document, the legend in a panel of its own on the right.
pub fn log_log_svg(
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[LogLogLine],
) -> Result<String, String> {
    use plotters::prelude::*;
    let all = lines.iter().flat_map(|l| l.2.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if lines.is_empty() {
        return Err("nothing to plot: no level has a positive error and run time".into());
    }
    let (x0, x1, y0, y1) = (x0 / 1.5, x1 * 1.5, y0 / 3.0, y1 * 3.0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1500, 850)).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| format!("cannot draw the plot: {e}");
        root.fill(&WHITE).map_err(|e| err(&e))?;
        // The chart on the left, the legend in a panel of its own on the right.
        let (plot_area, legend_area) = root.split_horizontally(1040);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(caption, ("sans-serif", 28))
            .margin(15)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .x_label_formatter(&|v| super::log_tick_label(*v))
            .y_label_formatter(&|v| super::log_tick_label(*v))
            .draw()
            .map_err(|e| err(&e))?;
        let legend_font = ("sans-serif", 16).into_font();
        for (k, (name, sweep_index, points)) in lines.iter().enumerate() {
            let (r, g, b) = LINE_COLOURS[k % LINE_COLOURS.len()];
            let colour = RGBColor(r, g, b).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    points.iter().cloned(),
                    colour.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            let y = 60 + 26 * k as i32;
            legend_area
                .draw(&PathElement::new(
                    vec![(5, y), (35, y)],
                    colour.stroke_width(3),
                ))
                .map_err(|e| err(&e))?;
            match sweep_index % 3 {
                0 => {
                    chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                        .map_err(|e| err(&e))?;
                    legend_area
                        .draw(&Circle::new((20, y), 4, colour.filled()))
                        .map_err(|e| err(&e))?;
                }
                1 => {
                    chart
                        .draw_series(
                            points
                                .iter()
                                .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
                        )
                        .map_err(|e| err(&e))?;
                    legend_area
                        .draw(&TriangleMarker::new((20, y), 6, colour.filled()))
                        .map_err(|e| err(&e))?;
                }
                _ => {
                    chart
                        .draw_series(
                            points
                                .iter()
                                .map(|&p| Cross::new(p, 5, colour.stroke_width(2))),
                        )
                        .map_err(|e| err(&e))?;
                    legend_area
                        .draw(&Cross::new((20, y), 5, colour.stroke_width(2)))
                        .map_err(|e| err(&e))?;
                }
            }
            legend_area
                .draw(&Text::new(
                    name.clone(),
                    (45, y - 8),
                    legend_font.clone().color(&BLACK),
                ))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
