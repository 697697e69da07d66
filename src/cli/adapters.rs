//! `lightbench adapters`: every adapter wgpu finds, with the index `--adapter`
//! takes, and the device tuning each would run with.

pub(crate) fn run() -> anyhow::Result<()> {
    let list = lightbench::gpu::adapters();
    if list.is_empty() {
        return Err(lightbench::Error::NoAdapter {
            detail: String::new(),
        }
        .into());
    }
    for (line, adapter) in lightbench::gpu::describe_adapters(&list).iter().zip(&list) {
        println!("{line}");
        let (defaults, tuning) = lightbench::gpu::adapter_tuning(adapter)?;
        println!(
            "   device tuning (override with {}=name=value,…):",
            lightbench::gpu::TUNING_VAR
        );
        for ((name, value), (_, default)) in tuning.rows().iter().zip(defaults.rows()) {
            let note = if *value == default {
                String::new()
            } else {
                format!("  (default {default})")
            };
            println!("     {name:<20} {value}{note}");
        }
    }
    Ok(())
}
