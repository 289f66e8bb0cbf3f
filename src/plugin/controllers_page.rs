//! The editor's Controllers page: the profile the player starts from, and for each bow and
//! finger control its sources, each with a response curve (range, shape, equal ratios,
//! the value until the controller first sends), drawn beside it. A source is chosen from a
//! menu or learnt: the next MIDI controller the player moves. Every widget is dragged or
//! clicked (no text to type: keyboard focus is unreliable in plugin windows), and every
//! change reaches the audio thread at its next block and the state at its next save.

use egui::{Color32, Sense, Stroke, pos2, vec2};

use super::mapping::MappingStore;
use crate::engine::mapping::{
    CC_NUMBERS, Curve, Mapping, Profile, ROUTES, Route, SHAPES, Source, Target,
};
use crate::engine::monitor::Monitor;

/// The colour of a response curve.
pub const CURVE_COLOUR: Color32 = Color32::from_rgb(230, 200, 70);

/// The page's state between frames (GUI thread only).
#[derive(Debug)]
pub struct ControllersPage {
    selected: Target,
    /// A route waiting for the next controller: its control and slot, and the monitor's
    /// count of controller events when learning began.
    learning: Option<(Target, usize, u32)>,
    /// Why the last change was refused, if it was (the mapping unchanged).
    error: Option<String>,
    /// The monitor's count of controller events this frame.
    heard: u32,
}

impl Default for ControllersPage {
    fn default() -> Self {
        Self {
            selected: Target::BowForce,
            learning: None,
            error: None,
            heard: 0,
        }
    }
}

/// What a source menu offers, beside "none".
enum Choice {
    None,
    Controller,
    Other(Source),
}

impl ControllersPage {
    pub fn ui(&mut self, ui: &mut egui::Ui, store: &MappingStore, monitor: &Monitor) {
        let mut mapping = store.mapping();
        let before = mapping;
        self.heard = monitor.last_controller().0;
        self.learn(&mut mapping, monitor);
        profiles(ui, &mut mapping);
        if let Some(problem) = store.problem() {
            ui.colored_label(
                Color32::from_rgb(230, 90, 70),
                format!("the saved mapping cannot be used ({problem}); the keyboard profile plays"),
            );
        }
        if let Some(e) = &self.error {
            ui.colored_label(Color32::from_rgb(230, 90, 70), format!("refused: {e}"));
        }
        ui.separator();
        ui.horizontal_top(|ui| {
            ui.vertical(|ui| {
                ui.set_width(230.0);
                for target in Target::ALL {
                    let label = format!("{}\n  {}", target.label(), mapping.describe(target));
                    ui.selectable_value(&mut self.selected, target, label);
                }
            });
            ui.separator();
            ui.vertical(|ui| self.routes(ui, &mut mapping));
        });
        if mapping != before {
            if mapping.routes != before.routes && mapping.name == before.name {
                mapping.name = Profile::Custom;
            }
            self.error = store.load(mapping).err();
        }
    }

    /// Takes the controller moved since learning began, if one was.
    fn learn(&mut self, mapping: &mut Mapping, monitor: &Monitor) {
        let Some((target, slot, since)) = self.learning else {
            return;
        };
        let (count, number) = monitor.last_controller();
        if count != since && CC_NUMBERS.contains(&number) {
            let mut routes = *mapping.routes(target);
            let route = routes[slot].get_or_insert_with(|| default_route(target));
            route.source = Source::Cc(number);
            mapping.set(target, routes);
            self.learning = None;
        }
    }

    /// The selected control's routes, one row each.
    fn routes(&mut self, ui: &mut egui::Ui, mapping: &mut Mapping) {
        let target = self.selected;
        ui.strong(target.label());
        ui.weak(if target.adds() {
            "the sources' degrees add to the bow angle parameter"
        } else {
            "the sources' factors multiply the parameter"
        });
        let mut routes = *mapping.routes(target);
        for (slot, route) in routes.iter_mut().enumerate() {
            ui.add_space(6.0);
            ui.push_id(slot, |ui| {
                ui.horizontal(|ui| {
                    ui.vertical(|ui| self.route(ui, target, slot, route));
                    if let Some(r) = route {
                        curve_plot(ui, target, &r.curve);
                    }
                });
            });
            if slot + 1 < ROUTES {
                ui.separator();
            }
        }
        mapping.set(target, routes);
    }

    /// One route's source and curve.
    fn route(&mut self, ui: &mut egui::Ui, target: Target, slot: usize, route: &mut Option<Route>) {
        let current = match route {
            None => "none".to_string(),
            Some(r) => r.source.label(),
        };
        let mut choice = None;
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("source")
                .selected_text(current)
                .width(150.0)
                .show_ui(ui, |ui| {
                    if ui.selectable_label(route.is_none(), "none").clicked() {
                        choice = Some(Choice::None);
                    }
                    let is_cc = matches!(
                        route,
                        Some(Route {
                            source: Source::Cc(_),
                            ..
                        })
                    );
                    if ui.selectable_label(is_cc, "MIDI controller").clicked() {
                        choice = Some(Choice::Controller);
                    }
                    for s in Source::OTHERS {
                        let on = route.is_some_and(|r| r.source == s);
                        if ui.selectable_label(on, s.label()).clicked() {
                            choice = Some(Choice::Other(s));
                        }
                    }
                });
            if let Some(Route {
                source: Source::Cc(n),
                ..
            }) = route
            {
                ui.label("CC");
                ui.add(egui::DragValue::new(n).range(CC_NUMBERS).speed(0.2));
            }
            let learning = self
                .learning
                .is_some_and(|(t, s, _)| t == target && s == slot);
            let text = if learning {
                "move a controller..."
            } else {
                "Learn"
            };
            if ui.selectable_label(learning, text).clicked() {
                self.learning = (!learning).then_some((target, slot, self.heard));
            }
        });
        match choice {
            Some(Choice::None) => *route = None,
            Some(Choice::Controller) => {
                let r = route.get_or_insert_with(|| default_route(target));
                if !matches!(r.source, Source::Cc(_)) {
                    r.source = Source::Cc(1);
                }
            }
            Some(Choice::Other(s)) => route.get_or_insert_with(|| default_route(target)).source = s,
            None => {}
        }
        let Some(r) = route else {
            return;
        };
        let range = target.range();
        let step = (range.end() - range.start()) / 400.0;
        ui.horizontal(|ui| {
            ui.label("from");
            ui.add(
                egui::DragValue::new(&mut r.curve.lo)
                    .range(range.clone())
                    .speed(step),
            );
            ui.label("to");
            ui.add(
                egui::DragValue::new(&mut r.curve.hi)
                    .range(range.clone())
                    .speed(step),
            );
            ui.weak(target.unit());
        });
        ui.horizontal(|ui| {
            ui.label("shape");
            ui.add(egui::Slider::new(&mut r.curve.shape, SHAPES).logarithmic(true));
            let ratios_possible = r.curve.lo > 0.0 && r.curve.hi > 0.0;
            if !ratios_possible {
                r.curve.geometric = false;
            }
            ui.add_enabled(
                ratios_possible,
                egui::Checkbox::new(&mut r.curve.geometric, "equal ratios"),
            );
        });
        ui.horizontal(|ui| {
            ui.label("until it sends");
            ui.add(egui::Slider::new(&mut r.rest, 0.0..=1.0));
        });
    }
}

/// The profile buttons: each replaces the whole mapping.
fn profiles(ui: &mut egui::Ui, mapping: &mut Mapping) {
    ui.horizontal_wrapped(|ui| {
        ui.strong("Profile");
        for p in Profile::SHIPPED {
            if ui.selectable_label(mapping.name == p, p.label()).clicked() {
                *mapping = p.mapping();
            }
        }
        if mapping.name == Profile::Custom {
            ui.label("(custom)");
        }
    });
}

/// A new route on `target`: the whole range of a factor from nothing to the set value, or
/// of the angle from none to 30 degrees.
fn default_route(target: Target) -> Route {
    let curve = if target.adds() {
        Curve::linear(0.0, 30.0)
    } else {
        Curve::linear(0.0, 1.0)
    };
    Route {
        source: Source::Cc(1),
        curve,
        rest: 0.0,
    }
}

/// The curve's value over the source's travel (0 to 1 across), on a scale from the least
/// to the most of its ends and the control's neutral value (dashed), both labelled.
fn curve_plot(ui: &mut egui::Ui, target: Target, curve: &Curve) {
    let (response, painter) = ui.allocate_painter(vec2(170.0, 90.0), Sense::hover());
    let rect = response.rect;
    painter.rect_stroke(
        rect,
        2.0,
        Stroke::new(1.0, Color32::from_gray(90)),
        egui::StrokeKind::Inside,
    );
    let neutral = target.neutral();
    let lo = curve.lo.min(curve.hi).min(neutral);
    let hi = curve.lo.max(curve.hi).max(neutral);
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        let pad = 0.08 * (hi - lo);
        (lo - pad, hi + pad)
    };
    let y = |v: f64| rect.bottom() - ((v - lo) / (hi - lo)).clamp(0.0, 1.0) as f32 * rect.height();
    let level = y(neutral);
    painter.add(egui::Shape::dashed_line(
        &[pos2(rect.left(), level), pos2(rect.right(), level)],
        Stroke::new(1.0, Color32::from_gray(120)),
        4.0,
        4.0,
    ));
    let points: Vec<egui::Pos2> = (0..=64)
        .map(|i| {
            let x = f64::from(i) / 64.0;
            pos2(rect.left() + x as f32 * rect.width(), y(curve.at(x)))
        })
        .collect();
    painter.add(egui::Shape::line(points, Stroke::new(2.0, CURVE_COLOUR)));
    let font = egui::FontId::proportional(11.0);
    let grey = Color32::from_gray(160);
    for (v, anchor) in [
        (curve.lo, egui::Align2::LEFT_TOP),
        (curve.hi, egui::Align2::RIGHT_TOP),
    ] {
        let at = pos2(
            if anchor == egui::Align2::LEFT_TOP {
                rect.left() + 3.0
            } else {
                rect.right() - 3.0
            },
            (y(v) + 2.0).min(rect.bottom() - 13.0),
        );
        painter.text(at, anchor, format!("{v:.2}"), font.clone(), grey);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Learning takes the next controller moved, not one heard before it began, and not a
    /// channel mode message; it fills an empty slot with a new route.
    #[test]
    fn learning_takes_the_next_controller_moved() {
        let monitor = Monitor::new();
        monitor.heard_controller(7);
        let mut page = ControllersPage {
            learning: Some((Target::BowAngle, 1, monitor.last_controller().0)),
            ..Default::default()
        };
        let mut mapping = Mapping::keyboard();
        page.learn(&mut mapping, &monitor);
        assert_eq!(
            mapping,
            Mapping::keyboard(),
            "CC7 was before learning began"
        );
        monitor.heard_controller(123);
        page.learn(&mut mapping, &monitor);
        assert_eq!(
            mapping,
            Mapping::keyboard(),
            "all notes off is not a controller"
        );
        monitor.heard_controller(33);
        page.learn(&mut mapping, &monitor);
        let route = mapping.routes(Target::BowAngle)[1].expect("a new route");
        assert_eq!(route.source, Source::Cc(33));
        assert_eq!(route.curve, Curve::linear(0.0, 30.0));
        assert!(page.learning.is_none(), "learnt once");
        mapping.validate().unwrap();
    }
}
