//! `lightbench adapters`: every adapter wgpu finds, with the index `--adapter`
//! takes.

pub(crate) fn run() -> anyhow::Result<()> {
    let list = lightbench::gpu::adapters();
    if list.is_empty() {
        return Err(lightbench::Error::NoAdapter {
            detail: String::new(),
        }
        .into());
    }
    for line in lightbench::gpu::describe_adapters(&list) {
        println!("{line}");
    }
    Ok(())
}
