//! `erhu export`: the matrices in Matrix Market format.

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_a: Args) -> anyhow::Result<()> {
    anyhow::bail!("export is not built yet")
}
