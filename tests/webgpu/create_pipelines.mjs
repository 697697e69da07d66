// Creates every module and pipeline of a `lightbench kernels` folder under Dawn,
// Chrome's WebGPU, through the npm package `webgpu` (Dawn's Node bindings):
// Tint compiles each module and checks each pipeline with its override
// constants, as Chrome would. Driven by tests/suite/webgpu.rs.
//
//   node tests/webgpu/create_pipelines.mjs DIR
//
// Prints one JSON line: the adapter, the counts, and every failure with its
// module, entry point and Dawn's message. Exit 0 when nothing failed, 1 when
// something did, 3 without an adapter.
import { create, globals } from 'webgpu';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';

Object.assign(globalThis, globals);
const dir = process.argv[2];
const manifest = JSON.parse(readFileSync(join(dir, 'manifest.json'), 'utf8'));
const started = performance.now();
const gpu = create(['backend=vulkan']);
const adapter = await gpu.requestAdapter();
if (!adapter) {
  console.log(JSON.stringify({ error: 'no WebGPU adapter' }));
  process.exit(3);
}
// The adapter's own limits (the kernels bind more storage buffers than
// WebGPU's defaults allow), and subgroups where the adapter has them.
const requiredLimits = {};
for (const name in adapter.limits) {
  if (typeof adapter.limits[name] === 'number') requiredLimits[name] = adapter.limits[name];
}
const requiredFeatures = ['subgroups'].filter((f) => adapter.features.has(f));
const device = await adapter.requestDevice({ requiredFeatures, requiredLimits });
const failures = [];
const modules = new Map();
for (const m of manifest.modules) {
  const code = readFileSync(join(dir, m.file), 'utf8');
  if (m.subgroups && !device.features.has('subgroups')) {
    failures.push({ module: m.file, message: 'the device has no subgroups feature' });
    continue;
  }
  device.pushErrorScope('validation');
  const module = device.createShaderModule({ code, label: m.file });
  const info = await module.getCompilationInfo();
  const scoped = await device.popErrorScope();
  const errors = info.messages.filter((x) => x.type === 'error');
  if (errors.length > 0 || scoped) {
    const first = errors[0];
    const where = first ? `:${first.lineNum}:${first.linePos}` : '';
    failures.push({ module: m.file + where, message: first ? first.message : scoped.message });
    continue;
  }
  modules.set(m.file, module);
}
// Pipeline creation fails by rejecting its promise (a GPUPipelineError), so
// several are created at once, keeping both cores of a small machine busy.
const uncaptured = [];
device.addEventListener('uncapturederror', (e) => uncaptured.push(String(e.error?.message ?? e)));
function descriptor(p, module) {
  if (p.stage === 'compute') {
    return { layout: 'auto', compute: { module, entryPoint: p.entry, constants: p.constants } };
  }
  const r = p.render;
  return {
    layout: 'auto',
    vertex: {
      module,
      entryPoint: p.entry,
      buffers: r.vertex_buffers.map((b) => ({
        arrayStride: b.stride,
        attributes: [{ shaderLocation: b.location, offset: 0, format: b.format }],
      })),
    },
    fragment: { module, entryPoint: p.fragment, targets: r.targets.map((format) => ({ format })) },
    depthStencil: { format: r.depth, depthWriteEnabled: true, depthCompare: 'less' },
    primitive: { topology: 'triangle-list' },
  };
}
let created = 0;
let next = 0;
async function worker() {
  while (next < manifest.pipelines.length) {
    const p = manifest.pipelines[next++];
    const module = modules.get(p.module);
    if (!module) continue;
    try {
      if (p.stage === 'compute') {
        await device.createComputePipelineAsync(descriptor(p, module));
      } else {
        await device.createRenderPipelineAsync(descriptor(p, module));
      }
      created += 1;
    } catch (e) {
      failures.push({ module: p.module, entry: p.entry, what: p.what, message: String(e.message ?? e) });
    }
  }
}
const concurrency = Number(process.env.LIGHTBENCH_DAWN_CONCURRENCY ?? 4);
await Promise.all(Array.from({ length: concurrency }, worker));
for (const message of uncaptured) failures.push({ module: '(device)', message });
const info = adapter.info ?? {};
console.log(
  JSON.stringify({
    adapter: { vendor: info.vendor, architecture: info.architecture, description: info.description },
    features: [...device.features],
    modules: manifest.modules.length,
    modules_compiled: modules.size,
    pipelines: manifest.pipelines.length,
    pipelines_created: created,
    seconds: (performance.now() - started) / 1000,
    failures,
  }),
);
device.destroy();
process.exit(failures.length === 0 ? 0 : 1);
