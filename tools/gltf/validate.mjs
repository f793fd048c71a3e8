// Validate every glTF file in scenes/gltf and scenes/gallery with the Khronos glTF-Validator: exit 1 on any error
// (warnings and hints are printed). Run: npm ci && npm run validate (from tools/gltf).
import { validateBytes } from "gltf-validator";
import { readFileSync, readdirSync } from "node:fs";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";

const scenes = join(dirname(fileURLToPath(import.meta.url)), "..", "..", "scenes");
let failed = false;
for (const dir of ["gltf", "gallery"].map((d) => join(scenes, d))) {
  for (const name of readdirSync(dir).filter((f) => /\.(gltf|glb)$/.test(f)).sort()) {
    const report = await validateBytes(new Uint8Array(readFileSync(join(dir, name))), {
      uri: name,
      externalResourceFunction: (uri) =>
        Promise.resolve(new Uint8Array(readFileSync(join(dir, decodeURIComponent(uri))))),
    });
    const { numErrors, numWarnings, numInfos, messages } = report.issues;
    console.log(`${name}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos`);
    for (const m of messages.filter((m) => m.severity <= 1)) {
      console.log(`  ${m.severity === 0 ? "error" : "warning"} ${m.code} ${m.pointer ?? ""}: ${m.message}`);
    }
    if (numErrors > 0) failed = true;
  }
}
process.exit(failed ? 1 : 0);
