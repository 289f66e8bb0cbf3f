//! The CLAP entry point: nice-plug's plugin (its [`Wrapper`]) behind a factory of this
//! crate's own, beside a preset-discovery factory that shows hosts the factory presets, and
//! the plugin's `preset-load` extension that loads one. nice-plug's own export macro offers
//! the plugin factory alone; everything else the plugin does is nice-plug's.
//!
//! Each instance the host gets is a `clap_plugin` of ours that shares nice-plug's instance
//! data (`plugin_data`) and callbacks, answering `get_extension` for `preset-load` itself.
//! A preset loads as a project's state would, through nice-plug's state extension: the
//! current state saved, the preset's patch written over it, and that loaded back.

use std::ffi::{CStr, c_char, c_void};
use std::sync::{Arc, OnceLock};

use clap_sys::entry::clap_plugin_entry;
use clap_sys::ext::preset_load::{
    CLAP_EXT_PRESET_LOAD, CLAP_EXT_PRESET_LOAD_COMPAT, clap_host_preset_load,
    clap_plugin_preset_load,
};
use clap_sys::ext::state::{CLAP_EXT_STATE, clap_plugin_state};
use clap_sys::factory::plugin_factory::{CLAP_PLUGIN_FACTORY_ID, clap_plugin_factory};
use clap_sys::factory::preset_discovery::{
    CLAP_PRESET_DISCOVERY_FACTORY_ID, CLAP_PRESET_DISCOVERY_FACTORY_ID_COMPAT,
    CLAP_PRESET_DISCOVERY_IS_FACTORY_CONTENT, CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN,
    clap_preset_discovery_factory, clap_preset_discovery_indexer, clap_preset_discovery_location,
    clap_preset_discovery_location_kind, clap_preset_discovery_metadata_receiver,
    clap_preset_discovery_provider, clap_preset_discovery_provider_descriptor,
};
use clap_sys::host::clap_host;
use clap_sys::plugin::{clap_plugin, clap_plugin_descriptor};
use clap_sys::stream::{clap_istream, clap_ostream};
use clap_sys::universal_plugin_id::clap_universal_plugin_id;
use clap_sys::version::CLAP_VERSION;
use nice_plug::plugin::PluginState;
use nice_plug::wrapper::clap::{PluginDescriptor, Wrapper};

use super::ErhuPlugin;
use super::presets::{FACTORY, FactoryPreset};

/// The CLAP plugin's entry point.
#[unsafe(no_mangle)]
#[used]
pub static clap_entry: clap_plugin_entry = clap_plugin_entry {
    clap_version: CLAP_VERSION,
    init: Some(init),
    deinit: Some(deinit),
    get_factory: Some(get_factory),
};

extern "C" fn init(_path: *const c_char) -> bool {
    nice_plug::wrapper::setup_logger::<ErhuPlugin>();
    true
}

extern "C" fn deinit() {}

extern "C" fn get_factory(id: *const c_char) -> *const c_void {
    if id.is_null() {
        return std::ptr::null();
    }
    // SAFETY: the host passes a nul-terminated id.
    let id = unsafe { CStr::from_ptr(id) };
    if id == CLAP_PLUGIN_FACTORY_ID {
        &PLUGIN_FACTORY as *const _ as *const c_void
    } else if id == CLAP_PRESET_DISCOVERY_FACTORY_ID
        || id == CLAP_PRESET_DISCOVERY_FACTORY_ID_COMPAT
    {
        &PRESET_FACTORY as *const _ as *const c_void
    } else {
        std::ptr::null()
    }
}

// The plugin factory: one plugin, nice-plug's.

static PLUGIN_FACTORY: clap_plugin_factory = clap_plugin_factory {
    get_plugin_count: Some(plugin_count),
    get_plugin_descriptor: Some(plugin_descriptor),
    create_plugin: Some(create_plugin),
};

fn descriptor() -> &'static PluginDescriptor {
    static D: OnceLock<PluginDescriptor> = OnceLock::new();
    D.get_or_init(PluginDescriptor::for_plugin::<ErhuPlugin>)
}

unsafe extern "C" fn plugin_count(_: *const clap_plugin_factory) -> u32 {
    1
}

unsafe extern "C" fn plugin_descriptor(
    _: *const clap_plugin_factory,
    index: u32,
) -> *const clap_plugin_descriptor {
    if index == 0 {
        descriptor().clap_plugin_descriptor()
    } else {
        std::ptr::null()
    }
}

/// An instance as the host holds it: our vtable first (the host's pointer is to it), then
/// nice-plug's own vtable and the host.
#[repr(C)]
struct Instance {
    plugin: clap_plugin,
    inner: *const clap_plugin,
    host: *const clap_host,
}

unsafe extern "C" fn create_plugin(
    _: *const clap_plugin_factory,
    host: *const clap_host,
    plugin_id: *const c_char,
) -> *const clap_plugin {
    // SAFETY: the host passes a nul-terminated id.
    if plugin_id.is_null() || unsafe { CStr::from_ptr(plugin_id) } != descriptor().clap_id() {
        return std::ptr::null();
    }
    // nice-plug's instance: its reference is released by its `destroy`.
    // SAFETY: `host` is the host's, valid for the instance's life.
    let wrapper = Arc::into_raw(unsafe { Wrapper::<ErhuPlugin>::new(host) });
    // SAFETY: `wrapper` is alive until `destroy`; its vtable is not borrowed elsewhere yet.
    let inner = unsafe { (*wrapper).clap_plugin.as_ptr() as *const clap_plugin };
    let mut plugin = unsafe { *inner };
    plugin.destroy = Some(destroy);
    plugin.get_extension = Some(get_extension);
    let instance = Box::new(Instance {
        plugin,
        inner,
        host,
    });
    Box::into_raw(instance) as *const clap_plugin
}

/// The instance behind the host's pointer.
///
/// # Safety
/// `plugin` must come from [`create_plugin`] and not yet be destroyed.
unsafe fn instance<'a>(plugin: *const clap_plugin) -> &'a Instance {
    unsafe { &*(plugin as *const Instance) }
}

unsafe extern "C" fn destroy(plugin: *const clap_plugin) {
    if plugin.is_null() {
        return;
    }
    // SAFETY: created by `create_plugin`; the host destroys each instance once.
    let instance = unsafe { Box::from_raw(plugin as *mut Instance) };
    // nice-plug's destroy reads only `plugin_data`, the same in both vtables.
    if let Some(inner_destroy) = unsafe { (*instance.inner).destroy } {
        unsafe { inner_destroy(plugin) };
    }
}

unsafe extern "C" fn get_extension(plugin: *const clap_plugin, id: *const c_char) -> *const c_void {
    if plugin.is_null() || id.is_null() {
        return std::ptr::null();
    }
    // SAFETY: the host passes its instance and a nul-terminated id.
    let name = unsafe { CStr::from_ptr(id) };
    if name == CLAP_EXT_PRESET_LOAD || name == CLAP_EXT_PRESET_LOAD_COMPAT {
        return &PRESET_LOAD as *const _ as *const c_void;
    }
    let inner = unsafe { instance(plugin).inner };
    match unsafe { (*inner).get_extension } {
        Some(f) => unsafe { f(plugin, id) },
        None => std::ptr::null(),
    }
}

// The preset-load extension.

static PRESET_LOAD: clap_plugin_preset_load = clap_plugin_preset_load {
    from_location: Some(preset_from_location),
};

unsafe extern "C" fn preset_from_location(
    plugin: *const clap_plugin,
    kind: clap_preset_discovery_location_kind,
    location: *const c_char,
    load_key: *const c_char,
) -> bool {
    if plugin.is_null() || load_key.is_null() || kind != CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN {
        return false;
    }
    // SAFETY: the host passes its instance and a nul-terminated key.
    let key = unsafe { CStr::from_ptr(load_key) }.to_string_lossy();
    let Some(preset) = FactoryPreset::find(&key) else {
        return false;
    };
    let loaded = unsafe { load_preset(plugin, preset) };
    let host = unsafe { instance(plugin).host };
    if loaded && !host.is_null() {
        // Tell the host, if it listens, which preset the plugin now plays.
        let ext = unsafe {
            (*host)
                .get_extension
                .map(|f| f(host, CLAP_EXT_PRESET_LOAD.as_ptr()))
        }
        .unwrap_or(std::ptr::null()) as *const clap_host_preset_load;
        if let Some(done) = unsafe { ext.as_ref() }.and_then(|e| e.loaded) {
            unsafe { done(host, kind, location, load_key) };
        }
    }
    loaded
}

/// Loads `preset` into the instance through its state extension: saved, rewritten, loaded.
///
/// # Safety
/// `plugin` must be a live instance from [`create_plugin`], on the main thread.
unsafe fn load_preset(plugin: *const clap_plugin, preset: FactoryPreset) -> bool {
    let state =
        unsafe { get_extension(plugin, CLAP_EXT_STATE.as_ptr()) } as *const clap_plugin_state;
    let Some(state) = (unsafe { state.as_ref() }) else {
        return false;
    };
    let (Some(save), Some(load)) = (state.save, state.load) else {
        return false;
    };
    let mut saved: Vec<u8> = Vec::new();
    let out = clap_ostream {
        ctx: &mut saved as *mut Vec<u8> as *mut c_void,
        write: Some(write_to_vec),
    };
    if !unsafe { save(plugin, &out) } {
        return false;
    }
    // nice-plug frames the state: a little-endian u64 length, then the JSON.
    let Some(body) = saved.get(8..) else {
        return false;
    };
    let Ok(mut current) = serde_json::from_slice::<PluginState>(body) else {
        return false;
    };
    if preset.apply_to(&mut current).is_err() {
        return false;
    }
    let Ok(json) = serde_json::to_vec(&current) else {
        return false;
    };
    let mut framed = (json.len() as u64).to_le_bytes().to_vec();
    framed.extend_from_slice(&json);
    let mut reader = Reader {
        bytes: &framed,
        at: 0,
    };
    let input = clap_istream {
        ctx: &mut reader as *mut Reader as *mut c_void,
        read: Some(read_from_slice),
    };
    unsafe { load(plugin, &input) }
}

unsafe extern "C" fn write_to_vec(
    stream: *const clap_ostream,
    buffer: *const c_void,
    size: u64,
) -> i64 {
    // SAFETY: `ctx` is the `Vec` of `load_preset`, alive for the call; `buffer` holds `size`.
    let out = unsafe { &mut *((*stream).ctx as *mut Vec<u8>) };
    let bytes = unsafe { std::slice::from_raw_parts(buffer as *const u8, size as usize) };
    out.extend_from_slice(bytes);
    size as i64
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

unsafe extern "C" fn read_from_slice(
    stream: *const clap_istream,
    buffer: *mut c_void,
    size: u64,
) -> i64 {
    // SAFETY: `ctx` is the `Reader` of `load_preset`; `buffer` has room for `size`.
    let r = unsafe { &mut *((*stream).ctx as *mut Reader) };
    let n = (size as usize).min(r.bytes.len() - r.at);
    unsafe {
        std::ptr::copy_nonoverlapping(r.bytes[r.at..].as_ptr(), buffer as *mut u8, n);
    }
    r.at += n;
    n as i64
}

// The preset-discovery factory: one provider, the factory presets inside the plugin.

static PRESET_FACTORY: clap_preset_discovery_factory = clap_preset_discovery_factory {
    count: Some(provider_count),
    get_descriptor: Some(provider_descriptor),
    create: Some(create_provider),
};

/// C strings the provider hands out, made once.
struct Strings {
    provider: clap_preset_discovery_provider_descriptor,
    names: Vec<std::ffi::CString>,
    descriptions: Vec<std::ffi::CString>,
    keys: Vec<std::ffi::CString>,
}

// SAFETY: the descriptor's pointers are to static C strings; nothing is mutated.
unsafe impl Send for Strings {}
unsafe impl Sync for Strings {}

fn strings() -> &'static Strings {
    static S: OnceLock<Strings> = OnceLock::new();
    S.get_or_init(|| {
        let c = |s: &str| std::ffi::CString::new(s.replace('\0', " ")).unwrap_or_default();
        Strings {
            provider: clap_preset_discovery_provider_descriptor {
                clap_version: CLAP_VERSION,
                id: c"org.erhu-project.erhu.factory-presets".as_ptr(),
                name: c"Erhu factory presets".as_ptr(),
                vendor: c"erhu project".as_ptr(),
            },
            names: FACTORY.iter().map(|p| c(&p.info().name)).collect(),
            descriptions: FACTORY.iter().map(|p| c(&p.info().description)).collect(),
            keys: FACTORY.iter().map(|p| c(p.id)).collect(),
        }
    })
}

unsafe extern "C" fn provider_count(_: *const clap_preset_discovery_factory) -> u32 {
    1
}

unsafe extern "C" fn provider_descriptor(
    _: *const clap_preset_discovery_factory,
    index: u32,
) -> *const clap_preset_discovery_provider_descriptor {
    if index == 0 {
        &strings().provider
    } else {
        std::ptr::null()
    }
}

/// A provider as the host holds it, with the indexer it reports its location to.
#[repr(C)]
struct Provider {
    provider: clap_preset_discovery_provider,
    indexer: *const clap_preset_discovery_indexer,
}

unsafe extern "C" fn create_provider(
    _: *const clap_preset_discovery_factory,
    indexer: *const clap_preset_discovery_indexer,
    provider_id: *const c_char,
) -> *const clap_preset_discovery_provider {
    let ours = unsafe { CStr::from_ptr(strings().provider.id) };
    if provider_id.is_null() || indexer.is_null() || unsafe { CStr::from_ptr(provider_id) } != ours
    {
        return std::ptr::null();
    }
    let provider = Box::new(Provider {
        provider: clap_preset_discovery_provider {
            desc: &strings().provider,
            provider_data: std::ptr::null_mut(),
            init: Some(provider_init),
            destroy: Some(provider_destroy),
            get_metadata: Some(provider_metadata),
            get_extension: Some(provider_extension),
        },
        indexer,
    });
    Box::into_raw(provider) as *const clap_preset_discovery_provider
}

unsafe extern "C" fn provider_init(provider: *const clap_preset_discovery_provider) -> bool {
    // SAFETY: created by `create_provider`.
    let indexer = unsafe { (*(provider as *const Provider)).indexer };
    let location = clap_preset_discovery_location {
        flags: CLAP_PRESET_DISCOVERY_IS_FACTORY_CONTENT,
        name: c"Factory presets".as_ptr(),
        kind: CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN,
        location: std::ptr::null(),
    };
    match unsafe { (*indexer).declare_location } {
        Some(declare) => unsafe { declare(indexer, &location) },
        None => false,
    }
}

unsafe extern "C" fn provider_destroy(provider: *const clap_preset_discovery_provider) {
    if !provider.is_null() {
        // SAFETY: created by `create_provider`, destroyed once.
        drop(unsafe { Box::from_raw(provider as *mut Provider) });
    }
}

unsafe extern "C" fn provider_metadata(
    _: *const clap_preset_discovery_provider,
    kind: clap_preset_discovery_location_kind,
    location: *const c_char,
    receiver: *const clap_preset_discovery_metadata_receiver,
) -> bool {
    if kind != CLAP_PRESET_DISCOVERY_LOCATION_PLUGIN || !location.is_null() || receiver.is_null() {
        return false;
    }
    // SAFETY: the host's receiver, alive for the call.
    let r = unsafe { &*receiver };
    let s = strings();
    let plugin_id = clap_universal_plugin_id {
        abi: c"clap".as_ptr(),
        id: descriptor().clap_id().as_ptr(),
    };
    for i in 0..FACTORY.len() {
        let Some(begin) = r.begin_preset else {
            return false;
        };
        if !unsafe { begin(receiver, s.names[i].as_ptr(), s.keys[i].as_ptr()) } {
            break;
        }
        unsafe {
            if let Some(f) = r.add_plugin_id {
                f(receiver, &plugin_id);
            }
            if let Some(f) = r.set_flags {
                f(receiver, CLAP_PRESET_DISCOVERY_IS_FACTORY_CONTENT);
            }
            if let Some(f) = r.set_description {
                f(receiver, s.descriptions[i].as_ptr());
            }
            if let Some(f) = r.add_creator {
                f(receiver, c"erhu project".as_ptr());
            }
        }
    }
    true
}

unsafe extern "C" fn provider_extension(
    _: *const clap_preset_discovery_provider,
    _: *const c_char,
) -> *const c_void {
    std::ptr::null()
}
