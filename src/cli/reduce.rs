//! `erhu reduce`: writes the modal asset.

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_a: Args) -> anyhow::Result<()> {
    anyhow::bail!("reduce is not built yet")
}
