//! The instrument without a host: nice-plug's standalone wrapper around the plugin, its
//! editor in a window of its own (`--backend dummy` plays to no device).

fn main() {
    nice_plug::prelude::nice_export_standalone::<erhu::plugin::ErhuPlugin>();
}
