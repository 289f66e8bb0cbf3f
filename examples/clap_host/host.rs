//! A minimal CLAP host on `clap-sys`: one plugin instance, activated for a sample rate and
//! a largest block, fed note events and block-sized output buffers. Shared by the
//! `clap_host` example (the host tests' CLAP render), `tests/plugin_clap.rs` and the
//! `process` benchmark, which play the plugin through the same ABI a DAW uses.

use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr;

use anyhow::{Result, anyhow, bail};
use clap_sys::audio_buffer::clap_audio_buffer;
use clap_sys::entry::clap_plugin_entry;
use clap_sys::events::{
    CLAP_CORE_EVENT_SPACE_ID, CLAP_EVENT_MIDI, CLAP_EVENT_NOTE_EXPRESSION, CLAP_EVENT_NOTE_OFF,
    CLAP_EVENT_NOTE_ON, CLAP_EVENT_PARAM_VALUE, CLAP_NOTE_EXPRESSION_TUNING, clap_event_header,
    clap_event_midi, clap_event_note, clap_event_note_expression, clap_event_param_value,
    clap_input_events, clap_output_events,
};
use clap_sys::ext::preset_load::{CLAP_EXT_PRESET_LOAD, clap_plugin_preset_load};
use clap_sys::ext::state::{CLAP_EXT_STATE, clap_plugin_state};
use clap_sys::factory::plugin_factory::{CLAP_PLUGIN_FACTORY_ID, clap_plugin_factory};
use clap_sys::factory::preset_discovery::{
    CLAP_PRESET_DISCOVERY_FACTORY_ID, CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN,
    clap_preset_discovery_factory, clap_preset_discovery_filetype, clap_preset_discovery_indexer,
    clap_preset_discovery_location, clap_preset_discovery_metadata_receiver,
    clap_preset_discovery_soundpack,
};
use clap_sys::host::clap_host;
use clap_sys::plugin::clap_plugin;
use clap_sys::process::clap_process;
use clap_sys::stream::{clap_istream, clap_ostream};
use clap_sys::universal_plugin_id::clap_universal_plugin_id;
use clap_sys::version::CLAP_VERSION;

/// A note event at a sample offset within its block.
#[derive(Clone, Copy, Debug)]
pub enum Note {
    On {
        key: u8,
        velocity: f64,
    },
    Off {
        key: u8,
    },
    /// CLAP's per-note tuning expression, in semitones.
    Tuning {
        key: u8,
        semitones: f64,
    },
    /// A MIDI 1.0 channel message, as a DAW passes a MIDI track's events on.
    Midi([u8; 3]),
    /// A parameter, by its string id, set to a plain value (an enum's variant index).
    Param {
        id: &'static str,
        value: f64,
    },
}

/// The CLAP id nice-plug gives the parameter with string id `id`: its Java-style string
/// hash with the top bit cleared (VST3 reserves it).
pub fn param_id(id: &str) -> u32 {
    let hash = id
        .bytes()
        .fold(0u32, |h, b| h.wrapping_mul(31).wrapping_add(u32::from(b)));
    hash & !(1 << 31)
}

/// One event as the CLAP ABI carries it; both layouts start with the header.
#[derive(Clone, Copy)]
#[repr(C)]
union Event {
    note: clap_event_note,
    expression: clap_event_note_expression,
    param: clap_event_param_value,
    midi: clap_event_midi,
}

impl Event {
    fn new(time: u32, note: Note) -> Self {
        let header = |type_: u16, size: usize| clap_event_header {
            size: size as u32,
            time,
            space_id: CLAP_CORE_EVENT_SPACE_ID,
            type_,
            flags: 0,
        };
        let note_event = |type_, key: u8, velocity| Event {
            note: clap_event_note {
                header: header(type_, std::mem::size_of::<clap_event_note>()),
                note_id: -1,
                port_index: 0,
                channel: 0,
                key: i16::from(key),
                velocity,
            },
        };
        match note {
            Note::On { key, velocity } => note_event(CLAP_EVENT_NOTE_ON, key, velocity),
            Note::Off { key } => note_event(CLAP_EVENT_NOTE_OFF, key, 0.0),
            Note::Midi(data) => Event {
                midi: clap_event_midi {
                    header: header(CLAP_EVENT_MIDI, std::mem::size_of::<clap_event_midi>()),
                    port_index: 0,
                    data,
                },
            },
            Note::Param { id, value } => Event {
                param: clap_event_param_value {
                    header: header(
                        CLAP_EVENT_PARAM_VALUE,
                        std::mem::size_of::<clap_event_param_value>(),
                    ),
                    param_id: param_id(id),
                    cookie: ptr::null_mut(),
                    note_id: -1,
                    port_index: -1,
                    channel: -1,
                    key: -1,
                    value,
                },
            },
            Note::Tuning { key, semitones } => Event {
                expression: clap_event_note_expression {
                    header: header(
                        CLAP_EVENT_NOTE_EXPRESSION,
                        std::mem::size_of::<clap_event_note_expression>(),
                    ),
                    expression_id: CLAP_NOTE_EXPRESSION_TUNING,
                    note_id: -1,
                    port_index: 0,
                    channel: 0,
                    key: i16::from(key),
                    value: semitones,
                },
            },
        }
    }

    fn header(&self) -> *const clap_event_header {
        // SAFETY: every variant is a `repr(C)` struct that begins with the header.
        unsafe { &self.note.header }
    }
}

unsafe extern "C" fn no_extension(_: *const clap_host, _: *const c_char) -> *const c_void {
    ptr::null()
}
unsafe extern "C" fn no_request(_: *const clap_host) {}

unsafe extern "C" fn events_size(list: *const clap_input_events) -> u32 {
    let events = unsafe { &*((*list).ctx as *const Vec<Event>) };
    events.len() as u32
}
unsafe extern "C" fn events_get(
    list: *const clap_input_events,
    index: u32,
) -> *const clap_event_header {
    let events = unsafe { &*((*list).ctx as *const Vec<Event>) };
    match events.get(index as usize) {
        Some(e) => e.header(),
        None => ptr::null(),
    }
}
unsafe extern "C" fn events_push(
    _: *const clap_output_events,
    _: *const clap_event_header,
) -> bool {
    true
}

/// The host's own description; the plugin keeps a pointer to it for its whole life.
struct HostInfo {
    _name: CString,
    host: clap_host,
}

/// One activated, processing plugin instance.
pub struct Instance {
    entry: *const clap_plugin_entry,
    plugin: *const clap_plugin,
    _host: Box<HostInfo>,
    max_block: usize,
    left: Vec<f32>,
    right: Vec<f32>,
    events: Vec<Event>,
    steady_time: i64,
}

impl Instance {
    /// Creates the entry's first plugin and activates it at `sample_rate` for blocks of
    /// up to `max_block` samples.
    ///
    /// # Safety
    /// `entry` must point to a valid CLAP entry (a loaded library's `clap_entry` or one
    /// linked in) that outlives the instance; `path` is what its `init` receives.
    pub unsafe fn new(
        entry: *const clap_plugin_entry,
        path: &CStr,
        sample_rate: f64,
        max_block: usize,
    ) -> Result<Self> {
        let name = CString::new("erhu clap_host")?;
        let host = Box::new(HostInfo {
            host: clap_host {
                clap_version: CLAP_VERSION,
                host_data: ptr::null_mut(),
                name: name.as_ptr(),
                vendor: name.as_ptr(),
                url: name.as_ptr(),
                version: name.as_ptr(),
                get_extension: Some(no_extension),
                request_restart: Some(no_request),
                request_process: Some(no_request),
                request_callback: Some(no_request),
            },
            _name: name,
        });
        unsafe {
            let e = &*entry;
            if !(e.init.ok_or(anyhow!("no init"))?)(path.as_ptr()) {
                bail!("clap_entry.init failed");
            }
            let factory =
                (e.get_factory.ok_or(anyhow!("no get_factory"))?)(CLAP_PLUGIN_FACTORY_ID.as_ptr())
                    as *const clap_plugin_factory;
            if factory.is_null() {
                bail!("no plugin factory");
            }
            let f = &*factory;
            let desc = (f.get_plugin_descriptor.ok_or(anyhow!("no descriptor"))?)(factory, 0);
            if desc.is_null() {
                bail!("no plugin in the factory");
            }
            let plugin = (f.create_plugin.ok_or(anyhow!("no create_plugin"))?)(
                factory,
                &host.host,
                (*desc).id,
            );
            if plugin.is_null() {
                bail!("create_plugin failed");
            }
            let p = &*plugin;
            if !(p.init.ok_or(anyhow!("no plugin init"))?)(plugin) {
                bail!("plugin init failed");
            }
            if !(p.activate.ok_or(anyhow!("no activate"))?)(
                plugin,
                sample_rate,
                1,
                max_block as u32,
            ) {
                bail!("activate failed at {sample_rate} Hz");
            }
            if !(p.start_processing.ok_or(anyhow!("no start_processing"))?)(plugin) {
                bail!("start_processing failed");
            }
            Ok(Self {
                entry,
                plugin,
                _host: host,
                max_block,
                left: vec![0.0; max_block],
                right: vec![0.0; max_block],
                events: Vec::with_capacity(64),
                steady_time: 0,
            })
        }
    }

    /// Processes one block of `out.len()` samples (at most the activated largest block)
    /// with `events` (sample offset within the block, in time order); the left channel
    /// goes to `out`.
    pub fn process(&mut self, events: &[(u32, Note)], out: &mut [f32]) {
        let n = out.len();
        assert!(n <= self.max_block, "block of {n} over {}", self.max_block);
        self.events.clear();
        self.events
            .extend(events.iter().map(|&(time, note)| Event::new(time, note)));
        let in_events = clap_input_events {
            ctx: &mut self.events as *mut Vec<Event> as *mut c_void,
            size: Some(events_size),
            get: Some(events_get),
        };
        let out_events = clap_output_events {
            ctx: ptr::null_mut(),
            try_push: Some(events_push),
        };
        let mut channels = [self.left.as_mut_ptr(), self.right.as_mut_ptr()];
        let mut buffer = clap_audio_buffer {
            data32: channels.as_mut_ptr(),
            data64: ptr::null_mut(),
            channel_count: 2,
            latency: 0,
            constant_mask: 0,
        };
        let process = clap_process {
            steady_time: self.steady_time,
            frames_count: n as u32,
            transport: ptr::null(),
            audio_inputs: ptr::null(),
            audio_outputs: &mut buffer,
            audio_inputs_count: 0,
            audio_outputs_count: 1,
            in_events: &in_events,
            out_events: &out_events,
        };
        // SAFETY: the plugin is activated and processing; every pointer lives to the call's end.
        unsafe { ((*self.plugin).process.expect("no process"))(self.plugin, &process) };
        out.copy_from_slice(&self.left[..n]);
        self.steady_time += n as i64;
    }

    /// Renders `total` samples in blocks of `block`, with `timeline` events (absolute sample,
    /// event) in time order.
    pub fn render(&mut self, timeline: &[(usize, Note)], total: usize, block: usize) -> Vec<f32> {
        let mut out = vec![0.0f32; total];
        let mut next = 0;
        let mut events = Vec::new();
        let mut t = 0;
        while t < total {
            let n = block.min(total - t);
            events.clear();
            while next < timeline.len() && timeline[next].0 < t + n {
                events.push(((timeline[next].0 - t) as u32, timeline[next].1));
                next += 1;
            }
            self.process(&events, &mut out[t..t + n]);
            t += n;
        }
        out
    }
}

/// A byte stream the plugin reads its state from.
struct ReadStream<'a> {
    bytes: &'a [u8],
    at: usize,
}

unsafe extern "C" fn stream_read(
    stream: *const clap_istream,
    buffer: *mut c_void,
    size: u64,
) -> i64 {
    // SAFETY: `ctx` is the `ReadStream` of `Instance::load_state`, alive for the call.
    let s = unsafe { &mut *((*stream).ctx as *mut ReadStream) };
    let n = (s.bytes.len() - s.at).min(usize::try_from(size).unwrap_or(usize::MAX));
    unsafe { ptr::copy_nonoverlapping(s.bytes[s.at..].as_ptr(), buffer as *mut u8, n) };
    s.at += n;
    n as i64
}

unsafe extern "C" fn stream_write(
    stream: *const clap_ostream,
    buffer: *const c_void,
    size: u64,
) -> i64 {
    // SAFETY: `ctx` is the `Vec` of `Instance::save_state`, alive for the call.
    let out = unsafe { &mut *((*stream).ctx as *mut Vec<u8>) };
    let n = usize::try_from(size).unwrap_or(0);
    out.extend_from_slice(unsafe { std::slice::from_raw_parts(buffer as *const u8, n) });
    n as i64
}

impl Instance {
    fn state_extension(&self) -> Option<&clap_plugin_state> {
        // SAFETY: the plugin is alive; a non-null extension outlives it.
        unsafe {
            let get = (*self.plugin).get_extension?;
            let ext = get(self.plugin, CLAP_EXT_STATE.as_ptr()) as *const clap_plugin_state;
            ext.as_ref()
        }
    }

    /// The plugin's state as the CLAP state extension saves it (what a DAW stores in a
    /// project); `None` if it has no state extension or the save fails.
    pub fn save_state(&self) -> Option<Vec<u8>> {
        let save = self.state_extension()?.save?;
        let mut out = Vec::new();
        let stream = clap_ostream {
            ctx: &mut out as *mut Vec<u8> as *mut c_void,
            write: Some(stream_write),
        };
        // SAFETY: the stream and its buffer outlive the call.
        unsafe { save(self.plugin, &stream) }.then_some(out)
    }

    /// Hands `bytes` to the plugin's state loader, as a DAW opening a project does, then
    /// lets the plugin run its main-thread tasks; returns whether the plugin accepted them.
    pub fn load_state(&self, bytes: &[u8]) -> bool {
        let Some(load) = self.state_extension().and_then(|e| e.load) else {
            return false;
        };
        let mut source = ReadStream { bytes, at: 0 };
        let stream = clap_istream {
            ctx: &mut source as *mut ReadStream as *mut c_void,
            read: Some(stream_read),
        };
        // SAFETY: the stream and its bytes outlive the call; main thread.
        let accepted = unsafe { load(self.plugin, &stream) };
        if let Some(on_main_thread) = unsafe { (*self.plugin).on_main_thread } {
            unsafe { on_main_thread(self.plugin) };
        }
        accepted
    }
}

impl Instance {
    /// Loads the preset `load_key` kept inside the plugin (CLAP's `preset-load` extension,
    /// as a host's preset browser does), then lets the plugin run its main-thread tasks;
    /// whether the plugin loaded it.
    pub fn load_preset(&self, load_key: &str) -> bool {
        let Ok(key) = CString::new(load_key) else {
            return false;
        };
        // SAFETY: the plugin is alive; a non-null extension outlives it; main thread.
        unsafe {
            let Some(get) = (*self.plugin).get_extension else {
                return false;
            };
            let ext =
                get(self.plugin, CLAP_EXT_PRESET_LOAD.as_ptr()) as *const clap_plugin_preset_load;
            let Some(load) = ext.as_ref().and_then(|e| e.from_location) else {
                return false;
            };
            let loaded = load(
                self.plugin,
                CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN,
                ptr::null(),
                key.as_ptr(),
            );
            if let Some(on_main_thread) = (*self.plugin).on_main_thread {
                on_main_thread(self.plugin);
            }
            loaded
        }
    }
}

/// A preset a provider listed: its name, load key, the plugin ids it is for, its flags.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ListedPreset {
    pub name: String,
    pub load_key: String,
    pub plugin_ids: Vec<String>,
    pub flags: u32,
}

/// What a crawl collects: the locations declared (their kind, and whether the location
/// pointer is null) and the presets listed.
#[derive(Default)]
pub struct Crawl {
    pub locations: Vec<(u32, bool)>,
    pub presets: Vec<ListedPreset>,
}

unsafe fn crawl_of<'a>(data: *mut c_void) -> &'a mut Crawl {
    unsafe { &mut *(data as *mut Crawl) }
}

unsafe extern "C" fn declare_filetype(
    _: *const clap_preset_discovery_indexer,
    _: *const clap_preset_discovery_filetype,
) -> bool {
    true
}

unsafe extern "C" fn declare_location(
    indexer: *const clap_preset_discovery_indexer,
    location: *const clap_preset_discovery_location,
) -> bool {
    unsafe {
        let l = &*location;
        crawl_of((*indexer).indexer_data)
            .locations
            .push((l.kind, l.location.is_null()));
    }
    true
}

unsafe extern "C" fn declare_soundpack(
    _: *const clap_preset_discovery_indexer,
    _: *const clap_preset_discovery_soundpack,
) -> bool {
    true
}

unsafe extern "C" fn indexer_extension(
    _: *const clap_preset_discovery_indexer,
    _: *const c_char,
) -> *const c_void {
    ptr::null()
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: a nul-terminated string from the provider.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn begin_preset(
    r: *const clap_preset_discovery_metadata_receiver,
    name: *const c_char,
    load_key: *const c_char,
) -> bool {
    unsafe {
        crawl_of((*r).receiver_data).presets.push(ListedPreset {
            name: text(name),
            load_key: text(load_key),
            ..ListedPreset::default()
        });
    }
    true
}

unsafe extern "C" fn add_plugin_id(
    r: *const clap_preset_discovery_metadata_receiver,
    id: *const clap_universal_plugin_id,
) {
    unsafe {
        if let Some(p) = crawl_of((*r).receiver_data).presets.last_mut() {
            p.plugin_ids
                .push(format!("{}:{}", text((*id).abi), text((*id).id)));
        }
    }
}

unsafe extern "C" fn set_flags(r: *const clap_preset_discovery_metadata_receiver, flags: u32) {
    unsafe {
        if let Some(p) = crawl_of((*r).receiver_data).presets.last_mut() {
            p.flags = flags;
        }
    }
}

unsafe extern "C" fn ignore_text(
    _: *const clap_preset_discovery_metadata_receiver,
    _: *const c_char,
) {
}

unsafe extern "C" fn ignore_error(
    _: *const clap_preset_discovery_metadata_receiver,
    _: i32,
    _: *const c_char,
) {
}

/// Crawls every preset provider of `entry`'s preset-discovery factory, as a host's preset
/// browser indexes a plugin: each provider's declared locations (kind, whether the location
/// pointer is null), and every preset found in the plugin-internal ones.
///
/// # Safety
/// `entry` must be a valid, initialised CLAP entry.
pub unsafe fn crawl_presets(entry: *const clap_plugin_entry) -> Result<Crawl> {
    let mut crawl = Crawl::default();
    unsafe {
        let e = &*entry;
        let factory = (e.get_factory.ok_or(anyhow!("no get_factory"))?)(
            CLAP_PRESET_DISCOVERY_FACTORY_ID.as_ptr(),
        ) as *const clap_preset_discovery_factory;
        let f = factory
            .as_ref()
            .ok_or(anyhow!("no preset-discovery factory"))?;
        let name = c"erhu clap_host";
        let indexer = clap_preset_discovery_indexer {
            clap_version: CLAP_VERSION,
            name: name.as_ptr(),
            vendor: name.as_ptr(),
            url: name.as_ptr(),
            version: name.as_ptr(),
            indexer_data: &mut crawl as *mut Crawl as *mut c_void,
            declare_filetype: Some(declare_filetype),
            declare_location: Some(declare_location),
            declare_soundpack: Some(declare_soundpack),
            get_extension: Some(indexer_extension),
        };
        for i in 0..(f.count.ok_or(anyhow!("no count"))?)(factory) {
            let desc = (f.get_descriptor.ok_or(anyhow!("no get_descriptor"))?)(factory, i);
            let desc = desc.as_ref().ok_or(anyhow!("no descriptor {i}"))?;
            let provider = (f.create.ok_or(anyhow!("no create"))?)(factory, &indexer, desc.id);
            let p = provider
                .as_ref()
                .ok_or(anyhow!("create failed for provider {i}"))?;
            if !(p.init.ok_or(anyhow!("no provider init"))?)(provider) {
                bail!("provider {i} init failed");
            }
            if p.desc.is_null() || CStr::from_ptr((*p.desc).id) != CStr::from_ptr(desc.id) {
                bail!("provider {i}'s descriptor differs from the factory's");
            }
            let receiver = clap_preset_discovery_metadata_receiver {
                receiver_data: indexer.indexer_data,
                on_error: Some(ignore_error),
                begin_preset: Some(begin_preset),
                add_plugin_id: Some(add_plugin_id),
                set_soundpack_id: Some(ignore_text),
                set_flags: Some(set_flags),
                add_creator: Some(ignore_text),
                set_description: Some(ignore_text),
                set_timestamps: None,
                add_feature: Some(ignore_text),
                add_extra_info: None,
            };
            let internal: Vec<(u32, bool)> = crawl_of(indexer.indexer_data)
                .locations
                .iter()
                .copied()
                .filter(|&(kind, _)| kind == CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN)
                .collect();
            for _ in internal {
                let get = p.get_metadata.ok_or(anyhow!("no get_metadata"))?;
                if !get(
                    provider,
                    CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN,
                    ptr::null(),
                    &receiver,
                ) {
                    bail!("get_metadata failed for provider {i}");
                }
            }
            if let Some(destroy) = p.destroy {
                destroy(provider);
            }
        }
    }
    Ok(crawl)
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: created, activated and started in `new`; torn down in the reverse order.
        unsafe {
            let p = &*self.plugin;
            if let Some(stop) = p.stop_processing {
                stop(self.plugin);
            }
            if let Some(deactivate) = p.deactivate {
                deactivate(self.plugin);
            }
            if let Some(destroy) = p.destroy {
                destroy(self.plugin);
            }
            if let Some(deinit) = (*self.entry).deinit {
                deinit();
            }
        }
    }
}

/// A phrase of notes as `tests/hosts/phrase.json` writes it.
#[derive(serde::Deserialize)]
pub struct Phrase {
    pub sample_rate: u32,
    pub duration: f64,
    pub notes: Vec<PhraseNote>,
}

#[derive(serde::Deserialize)]
pub struct PhraseNote {
    pub key: u8,
    pub velocity: f64,
    pub start: f64,
    pub end: f64,
}

impl Phrase {
    /// The phrase's events at `sample_rate`, in time order (note-offs before note-ons on
    /// the same sample). Velocities are quantised to MIDI's 7 bits, so a render matches the
    /// VST3 hosts' MIDI notes.
    pub fn timeline(&self, sample_rate: f64) -> Vec<(usize, Note)> {
        let at = |t: f64| (t * sample_rate).round() as usize;
        let mut events = Vec::new();
        for n in &self.notes {
            let velocity = (n.velocity * 127.0).round() / 127.0;
            events.push((
                at(n.start),
                Note::On {
                    key: n.key,
                    velocity,
                },
            ));
            events.push((at(n.end), Note::Off { key: n.key }));
        }
        events.sort_by_key(|&(t, e)| (t, matches!(e, Note::On { .. })));
        events
    }

    /// The phrase's length in samples at `sample_rate`.
    pub fn samples(&self, sample_rate: f64) -> usize {
        (self.duration * sample_rate).round() as usize
    }
}
