//! The player's editor (nice-plug-egui): Schelleng's diagram for the string being played
//! with the bow's live operating point, the bow point's scope and trajectory, the pitch,
//! every parameter in groups, and the output and CPU meters. It draws what the audio thread
//! publishes through [`Monitor`] (atomics, no locks); the force limits and the regime come
//! from the engine ([`SchellengLimits`], [`Regime`]), so nothing here is physics.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, StrokeKind, pos2, vec2};
use nice_plug::context::gui::GuiContext;
use nice_plug::editor::dpi::LogicalSize;
use nice_plug::prelude::*;
use nice_plug_egui::widgets::ParamSlider;
use nice_plug_egui::{EguiEditor, EguiEditorState, EguiNiceSettings, NiceEguiApp, RepaintNotifier};

use super::params::ErhuParams;
use super::presets::{FACTORY, FactoryPreset};
use super::redesign::{Progress, Status};
use crate::engine::monitor::{BowView, Monitor};
use crate::engine::regime::Regime;

/// The editor's size when first opened (logical pixels), and the smallest it shrinks to.
pub const DEFAULT_SIZE: (u32, u32) = (1000, 740);
pub const MIN_SIZE: (u32, u32) = (760, 600);

/// The diagram's axes: β and the bow force (N), both logarithmic.
const BETA_RANGE: (f64, f64) = (0.01, 0.5);
const FORCE_RANGE: (f64, f64) = (0.01, 20.0);

/// The colours of Schelleng's maximum and minimum force lines.
pub const MAX_FORCE_COLOUR: Color32 = Color32::from_rgb(235, 140, 60);
pub const MIN_FORCE_COLOUR: Color32 = Color32::from_rgb(120, 170, 255);

/// The colour of each regime's operating point.
pub fn regime_colour(r: Regime) -> Color32 {
    match r {
        Regime::Silent => Color32::from_rgb(150, 150, 150),
        Regime::Helmholtz => Color32::from_rgb(40, 200, 90),
        Regime::MultipleSlip => Color32::from_rgb(70, 130, 240),
        Regime::Raucous => Color32::from_rgb(235, 70, 50),
    }
}

/// Where `(beta, force)` falls in `rect` on the diagram's log axes (clamped to its edges).
pub fn diagram_point(rect: Rect, beta: f64, force: f64) -> Pos2 {
    let t = |v: f64, (lo, hi): (f64, f64)| {
        ((v.max(1e-12).ln() - lo.ln()) / (hi.ln() - lo.ln())).clamp(0.0, 1.0) as f32
    };
    pos2(
        rect.left() + t(beta, BETA_RANGE) * rect.width(),
        rect.bottom() - t(force, FORCE_RANGE) * rect.height(),
    )
}

/// The notes the editor's buttons hold, by MIDI key: each open string, an octave up on
/// each, and the outer string's second harmonic is one keyswitch away.
/// The keys the editor holds: each open string and its octave (on the erhu D4, A4, D5 and
/// A5), from the open strings' pitches the audio thread publishes (the erhu's until it has).
pub fn audition_keys(open_hz: [f64; 2]) -> [u8; 4] {
    let key = |hz: f64, fallback: i32| {
        let k = if hz.is_finite() && hz > 0.0 {
            crate::model::nearest_key(hz)
        } else {
            fallback
        };
        k.clamp(0, 115) as u8
    };
    let (inner, outer) = (key(open_hz[0], 62), key(open_hz[1], 69));
    [inner, outer, inner + 12, outer + 12]
}

/// The editor's state between frames (GUI thread only).
pub struct App {
    params: Arc<ErhuParams>,
    monitor: Arc<Monitor>,
    /// The key the editor holds (0: none), which the audio thread plays as a note.
    audition: Arc<AtomicU8>,
    /// The host's side of the parameters, from the editor's opening.
    gui: Option<GuiContext>,
    scope: Vec<[f32; 3]>,
    /// The file browser open for a Scala file, and which kind it picks.
    browser: Option<(egui_file::FileDialog, ScalaKind)>,
    /// Why the last file loaded was refused (the tuning unchanged), if it was.
    tuning_error: Option<String>,
    controllers: super::controllers_page::ControllersPage,
    page: Page,
    /// What the background re-reduction is doing.
    redesign: Arc<Progress>,
}

/// The editor's pages: the bow and the sound, the left hand's techniques, the tuning, the
/// controllers' mapping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Page {
    Play,
    Techniques,
    Tuning,
    Controllers,
    Instrument,
}

impl Page {
    pub const ALL: [Page; 5] = [
        Page::Play,
        Page::Techniques,
        Page::Tuning,
        Page::Controllers,
        Page::Instrument,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Page::Play => "Bow and sound",
            Page::Techniques => "Techniques",
            Page::Tuning => "Tuning",
            Page::Controllers => "Controllers",
            Page::Instrument => "Instrument",
        }
    }
}

/// The two Scala files a tuning takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalaKind {
    Scale,
    Keymap,
}

impl ScalaKind {
    fn extension(self) -> &'static str {
        match self {
            ScalaKind::Scale => "scl",
            ScalaKind::Keymap => "kbm",
        }
    }
}

/// The tuning with the Scala file at `path` (its kind by `kind`) loaded into `store`, or why
/// it was refused: unreadable, not a Scala file, or a keyboard map the scale cannot play.
/// Refused, the tuning is unchanged.
pub fn load_scala_file(
    store: &super::tuning::TuningStore,
    kind: ScalaKind,
    path: &std::path::Path,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let file = super::tuning::ScalaFile {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        text,
    };
    let mut files = store.files();
    match kind {
        ScalaKind::Scale => files.scale = Some(file),
        ScalaKind::Keymap => files.keymap = Some(file),
    }
    store.load(files)
}

/// The editor for `params`, drawing `monitor` and holding notes through `audition`, opened
/// at the size the state saved.
pub fn create(
    params: Arc<ErhuParams>,
    monitor: Arc<Monitor>,
    audition: Arc<AtomicU8>,
    redesign: Arc<Progress>,
) -> Option<EguiEditor<App>> {
    let (w, h) = params
        .editor_size
        .lock()
        .map(|size| *size)
        .unwrap_or(DEFAULT_SIZE);
    let size = LogicalSize::new(f64::from(w.max(MIN_SIZE.0)), f64::from(h.max(MIN_SIZE.1)));
    let state = EguiEditorState::from_size(size, 1.0);
    let min = LogicalSize::new(MIN_SIZE.0 as f32, MIN_SIZE.1 as f32);
    let settings = EguiNiceSettings::new()
        .with_tile("Erhu")
        .with_resize_hint(ResizeHint::resizable().with_min_logical_size(min));
    let app = App {
        params,
        monitor,
        audition,
        gui: None,
        scope: Vec::with_capacity(crate::engine::monitor::SCOPE_LEN),
        browser: None,
        tuning_error: None,
        controllers: Default::default(),
        page: Page::Play,
        redesign,
    };
    nice_plug_egui::create_egui_editor(state, RepaintNotifier::new(), settings, app)
}

impl NiceEguiApp for App {
    fn build(
        &mut self,
        _egui: egui::Context,
        gui: GuiContext,
        _frame: &mut nice_plug_egui::Frame,
    ) -> Result<(), nice_plug_egui::baseview::HandlerError> {
        self.gui = Some(gui);
        Ok(())
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut nice_plug_egui::Frame) {
        // Redrawn continuously: the monitor changes with every block.
        ui.ctx().request_repaint();
        let view = self.monitor.view();
        self.monitor.scope_into(&mut self.scope);
        header(ui, &view);
        ui.horizontal(|ui| {
            audition(ui, &self.audition, view.open_hz);
            ui.separator();
            if let Some(gui) = &self.gui {
                presets(ui, &self.params, gui);
            }
        });
        ui.horizontal(|ui| {
            for page in Page::ALL {
                ui.selectable_value(&mut self.page, page, page.title());
            }
        });
        ui.separator();
        let Some(gui) = &self.gui else {
            return;
        };
        let setter = gui.param_setter();
        let p = &self.params;
        match self.page {
            Page::Play => {
                let width = ui.available_width();
                // The panels leave room below for the controls' six rows.
                let below = 6.0 * ROW_HEIGHT + 40.0;
                let w = ((width - 24.0) / 2.0).max(200.0);
                let size = vec2(w, (0.8 * w).min(ui.available_height() - below).max(160.0));
                ui.horizontal(|ui| {
                    schelleng_panel(ui, &view, size);
                    ui.vertical(|ui| scope_panel(ui, &self.scope, &view, size));
                });
                ui.separator();
                play_controls(ui, p, &setter);
            }
            Page::Techniques => technique_controls(ui, p, &setter),
            Page::Tuning => tuning_page(ui, p, &setter, &mut self.browser, &mut self.tuning_error),
            Page::Controllers => self.controllers.ui(ui, &p.mapping, &self.monitor),
            Page::Instrument => instrument_page(ui, p, &setter, &self.redesign),
        }
        self.browse(ui.ctx());
    }

    fn resized(&mut self, size: nice_plug_egui::baseview::WindowSize) {
        if let Ok(mut saved) = self.params.editor_size.lock() {
            *saved = (
                size.logical.width.round() as u32,
                size.logical.height.round() as u32,
            );
        }
    }

    fn editor_closed(&mut self) {
        self.gui = None;
    }
}

impl App {
    /// Shows the file browser while it is open, and loads the file picked in it.
    fn browse(&mut self, ctx: &egui::Context) {
        let Some((dialog, kind)) = &mut self.browser else {
            return;
        };
        if dialog.show(ctx).selected() {
            if let Some(path) = dialog.path() {
                self.tuning_error = load_scala_file(&self.params.tuning, *kind, path).err();
            }
            self.browser = None;
        } else if !dialog.visible() {
            self.browser = None;
        }
    }
}

/// The A4 reference, the Scala files loaded, buttons to load others or go back to equal
/// temperament, why a file was refused, and the pitches the keys play.
fn tuning_page(
    ui: &mut egui::Ui,
    p: &ErhuParams,
    setter: &ParamSetter,
    browser: &mut Option<(egui_file::FileDialog, ScalaKind)>,
    error: &mut Option<String>,
) {
    ui.strong("Tuning");
    slider(ui, &p.a4, setter);
    let files = p.tuning.files();
    ui.label(files.describe());
    if files.keymap.is_some() {
        ui.weak("keys from the map's reference; A4 tunes the strings");
    }
    ui.horizontal_wrapped(|ui| {
        for (kind, label) in [
            (ScalaKind::Scale, "Scale..."),
            (ScalaKind::Keymap, "Key map..."),
        ] {
            let enabled = kind == ScalaKind::Scale || files.scale.is_some();
            if ui.add_enabled(enabled, egui::Button::new(label)).clicked() {
                let ext = kind.extension();
                let filter: egui_file::Filter<std::path::PathBuf> =
                    Box::new(move |path: &std::path::Path| {
                        path.extension()
                            .is_some_and(|e| e.eq_ignore_ascii_case(ext))
                    });
                let mut dialog = egui_file::FileDialog::open_file()
                    .title(match kind {
                        ScalaKind::Scale => "A Scala scale (.scl)",
                        ScalaKind::Keymap => "A Scala keyboard map (.kbm)",
                    })
                    .show_files_filter(filter)
                    .show_new_folder(false)
                    .show_rename(false);
                dialog.open();
                *browser = Some((dialog, kind));
            }
        }
        if ui
            .add_enabled(files.scale.is_some(), egui::Button::new("Equal"))
            .clicked()
        {
            // No files is equal temperament: it cannot be refused.
            *error = p.tuning.load(super::tuning::TuningFiles::default()).err();
        }
    });
    if let Some(e) = error.as_ref().or(p.tuning.problem().as_ref()) {
        ui.colored_label(Color32::from_rgb(230, 90, 70), format!("refused: {e}"));
    }
    ui.add_space(8.0);
    key_table(ui, &files, f64::from(p.a4.value()));
}

/// A MIDI key's name, middle C (60) as C4.
pub fn key_name(key: u8) -> String {
    const NAMES: [&str; 12] = [
        "C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B",
    ];
    format!(
        "{}{}",
        NAMES[usize::from(key % 12)],
        i32::from(key / 12) - 1
    )
}

/// The pitch of each key over the erhu's range (D4 to A6), and its distance from 12-tone
/// equal temperament at 440 Hz: what the player will hear the keys play.
fn key_table(ui: &mut egui::Ui, files: &super::tuning::TuningFiles, a4: f64) {
    let Ok(table) = files.tuning() else {
        return;
    };
    let tuning = table.with_a4(a4);
    ui.strong("The keys");
    egui::ScrollArea::vertical().show(ui, |ui| {
        egui::Grid::new("keys").striped(true).show(ui, |ui| {
            for key in 62u8..=93 {
                ui.label(key_name(key));
                match tuning.hz(key) {
                    Some(hz) => {
                        let et = 440.0 * ((f64::from(key) - 69.0) / 12.0).exp2();
                        ui.label(format!("{hz:.2} Hz"));
                        ui.label(format!("{:+.1} cents", 1200.0 * (hz / et).log2()));
                    }
                    None => {
                        ui.weak("silent");
                        ui.label("");
                    }
                }
                ui.end_row();
            }
        });
    });
}

/// The note, its deviation, where the finger is, and the meters.
fn header(ui: &mut egui::Ui, v: &BowView) {
    ui.horizontal(|ui| {
        ui.heading("Erhu");
        ui.separator();
        match v.string {
            Some(st) if v.wanted_hz > 0.0 => {
                let cents = if v.heard_hz > 0.0 {
                    format!("{:+.1} cents", 1200.0 * (v.heard_hz / v.wanted_hz).log2())
                } else {
                    "—".to_string()
                };
                ui.label(format!(
                    "{} string, {:.1} Hz heard against {:.1} wanted: {cents}",
                    match st {
                        crate::model::StringId::Inner => "inner",
                        crate::model::StringId::Outer => "outer",
                    },
                    v.heard_hz,
                    v.wanted_hz
                ));
                ui.separator();
                ui.label(format!(
                    "finger {:.1} cm from the nut, bow {:.1} cm from the bridge (β {:.3})",
                    100.0 * (v.open_length - v.length).max(0.0),
                    100.0 * v.bow_position,
                    v.beta()
                ));
            }
            _ => {
                ui.label("not playing");
            }
        }
    });
    ui.horizontal(|ui| {
        meter(ui, "output", v.level, 1.0);
        meter(ui, "CPU", v.cpu, 1.0);
        let (dot, _) = ui.allocate_exact_size(vec2(14.0, 14.0), Sense::hover());
        ui.painter()
            .circle_filled(dot.center(), 6.0, regime_colour(v.regime));
        ui.label(egui::RichText::new(v.regime.name()).color(regime_colour(v.regime)));
    });
}

/// Buttons that hold a note, so the bow can be watched without a keyboard: one held at a
/// time, a second click releases it.
fn audition(ui: &mut egui::Ui, held: &AtomicU8, open_hz: [f64; 2]) {
    ui.label("hold a note:");
    let now = held.load(Ordering::Relaxed);
    for key in audition_keys(open_hz) {
        if ui.selectable_label(now == key, key_name(key)).clicked() {
            held.store(if now == key { 0 } else { key }, Ordering::Relaxed);
        }
    }
}

/// The factory presets: choosing one loads its patch through the host's state, so the
/// host hears of every parameter it changes (the tuning and the editor's size are kept).
fn presets(ui: &mut egui::Ui, p: &ErhuParams, gui: &GuiContext) {
    let loaded = p.preset.lock().map(|s| s.clone()).unwrap_or_default();
    let shown = FactoryPreset::find(&loaded)
        .map(|f| f.info().name)
        .unwrap_or_else(|| "(none)".into());
    ui.label("preset:");
    egui::ComboBox::from_id_salt("preset")
        .selected_text(shown)
        .width(260.0)
        .show_ui(ui, |ui| {
            for preset in FACTORY {
                let info = preset.info();
                let chosen = ui
                    .selectable_label(preset.id == loaded, &info.name)
                    .on_hover_text(&info.description)
                    .clicked();
                if chosen {
                    let mut state = gui.get_state();
                    if preset.apply_to(&mut state).is_ok() {
                        gui.set_state(state);
                    }
                }
            }
        });
}

fn meter(ui: &mut egui::Ui, name: &str, value: f64, full: f64) {
    ui.label(name);
    let (rect, _) = ui.allocate_exact_size(vec2(160.0, 12.0), Sense::hover());
    let p = ui.painter();
    p.rect_filled(rect, 2.0, Color32::from_gray(40));
    let share = (value / full).clamp(0.0, 1.0) as f32;
    let fill = Rect::from_min_size(rect.min, vec2(share * rect.width(), rect.height()));
    let colour = if share > 0.9 {
        Color32::from_rgb(230, 70, 50)
    } else {
        Color32::from_rgb(90, 180, 220)
    };
    p.rect_filled(fill, 2.0, colour);
    ui.label(format!("{:.0}%", 100.0 * value / full));
}

/// Schelleng's diagram: bow force against β, the string's limits and the bow.
fn schelleng_panel(ui: &mut egui::Ui, v: &BowView, size: egui::Vec2) {
    let (response, p) = ui.allocate_painter(size, Sense::hover());
    let outer = response.rect;
    let plot = Rect::from_min_max(outer.min + vec2(48.0, 8.0), outer.max - vec2(8.0, 36.0));
    p.rect_filled(outer, 4.0, Color32::from_gray(24));
    p.rect_stroke(
        plot,
        0.0,
        Stroke::new(1.0, Color32::from_gray(90)),
        StrokeKind::Inside,
    );
    let grid = Stroke::new(0.5, Color32::from_gray(55));
    let small = FontId::proportional(11.0);
    for beta in [0.01, 0.02, 0.05, 0.1, 0.2, 0.5] {
        let a = diagram_point(plot, beta, FORCE_RANGE.0);
        p.line_segment([a, pos2(a.x, plot.top())], grid);
        p.text(
            a + vec2(0.0, 4.0),
            Align2::CENTER_TOP,
            beta,
            small.clone(),
            Color32::GRAY,
        );
    }
    for force in [0.01, 0.1, 1.0, 10.0] {
        let a = diagram_point(plot, BETA_RANGE.0, force);
        p.line_segment([a, pos2(plot.right(), a.y)], grid);
        p.text(
            a - vec2(4.0, 0.0),
            Align2::RIGHT_CENTER,
            format!("{force} N"),
            small.clone(),
            Color32::GRAY,
        );
    }
    p.text(
        pos2(plot.center().x, outer.bottom() - 4.0),
        Align2::CENTER_BOTTOM,
        "β, the bow's distance from the bridge over the sounding length",
        small.clone(),
        Color32::LIGHT_GRAY,
    );
    let Some(limits) = v.limits() else {
        p.text(
            plot.center(),
            Align2::CENTER_CENTER,
            "bow a note",
            FontId::proportional(16.0),
            Color32::GRAY,
        );
        return;
    };
    let betas: Vec<f64> = (0..=64)
        .map(|i| BETA_RANGE.0 * (BETA_RANGE.1 / BETA_RANGE.0).powf(i as f64 / 64.0))
        .collect();
    // Only where the line is on the force axis: clamped to its edges, a limit would seem
    // to level off.
    let line = |f: &dyn Fn(f64) -> f64| -> Vec<Pos2> {
        betas
            .iter()
            .map(|&b| (b, f(b)))
            .filter(|&(_, force)| (FORCE_RANGE.0..=FORCE_RANGE.1).contains(&force))
            .map(|(b, force)| diagram_point(plot, b, force))
            .collect()
    };
    p.line(
        line(&|b| limits.max_force(b)),
        Stroke::new(2.0, MAX_FORCE_COLOUR),
    );
    p.line(
        line(&|b| limits.min_force(b)),
        Stroke::new(2.0, MIN_FORCE_COLOUR),
    );
    p.text(
        plot.left_top() + vec2(6.0, 4.0),
        Align2::LEFT_TOP,
        "maximum force",
        small.clone(),
        MAX_FORCE_COLOUR,
    );
    p.text(
        plot.left_top() + vec2(6.0, 18.0),
        Align2::LEFT_TOP,
        "minimum force",
        small,
        MIN_FORCE_COLOUR,
    );
    if v.bow_force > 0.0 {
        let at = diagram_point(plot, v.beta(), v.bow_force);
        p.circle_filled(at, 7.0, regime_colour(v.regime));
        p.circle_stroke(at, 7.0, Stroke::new(1.5, Color32::WHITE));
    }
}

/// The bow point's velocity over the scope's span and its y-z trajectory (fig. 14).
fn scope_panel(ui: &mut egui::Ui, scope: &[[f32; 3]], v: &BowView, size: egui::Vec2) {
    let (response, p) = ui.allocate_painter(vec2(size.x, size.y * 0.475), Sense::hover());
    let rect = response.rect;
    p.rect_filled(rect, 4.0, Color32::from_gray(24));
    let peak = scope.iter().fold(1e-9f32, |m, s| m.max(s[0].abs()));
    let n = scope.len().max(2) as f32;
    let trace: Vec<Pos2> = scope
        .iter()
        .enumerate()
        .map(|(i, s)| {
            pos2(
                rect.left() + rect.width() * i as f32 / (n - 1.0),
                rect.center().y - 0.45 * rect.height() * s[0] / peak,
            )
        })
        .collect();
    p.line(trace, Stroke::new(1.2, regime_colour(v.regime)));
    p.text(
        rect.left_top() + vec2(6.0, 4.0),
        Align2::LEFT_TOP,
        format!("bow-point velocity, ±{peak:.2} m/s"),
        FontId::proportional(11.0),
        Color32::LIGHT_GRAY,
    );
    let (response, p) = ui.allocate_painter(vec2(size.x, size.y * 0.5), Sense::hover());
    let rect = response.rect;
    p.rect_filled(rect, 4.0, Color32::from_gray(24));
    let reach = scope
        .iter()
        .fold(1e-12f32, |m, s| m.max(s[1].abs()).max(s[2].abs()));
    let scale = 0.45 * rect.height().min(rect.width()) / reach;
    let path: Vec<Pos2> = scope
        .iter()
        .map(|s| rect.center() + vec2(s[1] * scale, -s[2] * scale))
        .collect();
    p.line(path, Stroke::new(1.0, Color32::from_rgb(220, 200, 90)));
    p.text(
        rect.left_top() + vec2(6.0, 4.0),
        Align2::LEFT_TOP,
        format!("bow point y-z, ±{:.2} mm", 1e3 * reach),
        FontId::proportional(11.0),
        Color32::LIGHT_GRAY,
    );
}

/// Height of one labelled slider (logical pixels).
const ROW_HEIGHT: f32 = 43.0;

/// The bow, the friction and the output, in groups: drag a slider (shift for fine),
/// double-click to reset; the sliders tell the host where a gesture begins and ends, so
/// automation records it.
fn play_controls(ui: &mut egui::Ui, p: &ErhuParams, setter: &ParamSetter) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.columns(3, |cols| {
            group(&mut cols[0], "Bow", |ui| {
                slider(ui, &p.bow_force, setter);
                slider(ui, &p.bow_speed, setter);
                slider(ui, &p.bow_position, setter);
                slider(ui, &p.bow_angle, setter);
                slider(ui, &p.string, setter);
            });
            group(&mut cols[1], "Friction and model", |ui| {
                slider(ui, &p.mu_s, setter);
                slider(ui, &p.mu_d, setter);
                slider(ui, &p.v0, setter);
                slider(ui, &p.model, setter);
                slider(ui, &p.damping, setter);
            });
            group(&mut cols[2], "Output", |ui| {
                slider(ui, &p.output, setter);
                slider(ui, &p.level, setter);
                slider(ui, &p.mic_distance, setter);
                slider(ui, &p.mic_angle, setter);
                slider(ui, &p.mic_spread, setter);
                slider(ui, &p.mic_compensated, setter);
            });
        });
    });
}

/// The left hand and the bow's techniques: vibrato and slides, and the technique played
/// with its rates.
fn technique_controls(ui: &mut egui::Ui, p: &ErhuParams, setter: &ParamSetter) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.columns(2, |cols| {
            group(&mut cols[0], "Vibrato and slides", |ui| {
                slider(ui, &p.vibrato_kind, setter);
                slider(ui, &p.vibrato_rate, setter);
                slider(ui, &p.vibrato_depth, setter);
                slider(ui, &p.slide_kind, setter);
                slider(ui, &p.portamento, setter);
                slider(ui, &p.bend_range, setter);
            });
            group(&mut cols[1], "Technique", |ui| {
                slider(ui, &p.technique, setter);
                slider(ui, &p.tremolo_rate, setter);
                slider(ui, &p.tremolo_sync, setter);
                slider(ui, &p.trill_rate, setter);
                slider(ui, &p.trill_interval, setter);
                slider(ui, &p.spiccato_rate, setter);
                slider(ui, &p.pluck_force, setter);
            });
        });
    });
}

/// The luthier's controls, and what the background reduction is doing.
fn instrument_page(ui: &mut egui::Ui, p: &ErhuParams, setter: &ParamSetter, redesign: &Progress) {
    let i = &p.instrument;
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.columns(2, |cols| {
            group(&mut cols[0], "The instrument", |ui| {
                slider(ui, &i.family, setter);
                slider(ui, &i.skin_tension, setter);
                slider(ui, &i.skin_thickness, setter);
                slider(ui, &i.box_depth, setter);
            });
            group(&mut cols[1], "Strings and suppressor", |ui| {
                slider(ui, &i.string_tension, setter);
                slider(ui, &i.qianjin, setter);
                slider(ui, &i.suppressor, setter);
                slider(ui, &i.suppressor_pressure, setter);
            });
        });
        ui.separator();
        let (text, colour) = match redesign.status() {
            Status::Playing => ("playing", Color32::from_rgb(90, 190, 110)),
            Status::Settling => ("waiting for the controls to rest", Color32::GRAY),
            Status::Reducing => ("reducing the new design", Color32::from_rgb(230, 180, 60)),
            Status::Refused => ("refused", Color32::from_rgb(230, 90, 70)),
        };
        ui.horizontal(|ui| {
            ui.colored_label(colour, text);
            if redesign.status() == Status::Reducing {
                ui.add(egui::ProgressBar::new(redesign.done()).show_percentage());
            }
        });
        ui.label(redesign.message());
        ui.weak(
            "Each control is a ratio to the family member's own value. A change is reduced on \
             a background thread (the coarse mesh with the air, some 20 s) while the old \
             instrument plays on, then faded in; the last four designs are kept.",
        );
    });
}

fn group(ui: &mut egui::Ui, title: &str, add: impl FnOnce(&mut egui::Ui)) {
    ui.vertical(|ui| {
        ui.strong(title);
        add(ui);
    });
}

/// Room a slider leaves beside it for its value's text.
const VALUE_WIDTH: f32 = 100.0;

fn slider<P: Param>(ui: &mut egui::Ui, param: &P, setter: &ParamSetter) {
    ui.label(param.name());
    let width = (ui.available_width() - VALUE_WIDTH).max(40.0);
    ui.add(ParamSlider::for_param(param, setter).with_width(width));
}
