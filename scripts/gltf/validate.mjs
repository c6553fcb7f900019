// Validate glTF files with the Khronos glTF-Validator; prints one JSON report per file:
// {"file", "errors", "warnings", "infos", "messages": [{code, severity, pointer, message}]}.
// Usage: node validate.mjs FILE...   (the validator is looked up in NODE_PATH / .node)
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const here = path.dirname(new URL(import.meta.url).pathname);
const roots = [process.env.FACER_NODE_MODULES, path.join(here, "..", "..", ".node", "node_modules")]
  .filter(Boolean);
let validator = null;
for (const root of roots) {
  try { validator = require(path.join(root, "gltf-validator")); break; } catch (e) { /* next */ }
}
if (validator === null) {
  console.error("gltf-validator not found in " + roots.join(", ") + " (run: make node-tools)");
  process.exit(3);
}
const out = [];
for (const file of process.argv.slice(2)) {
  const dir = path.dirname(file);
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
      fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) =>
        err ? reject(err.toString()) : resolve(new Uint8Array(data)));
    }),
  });
  const severity = ["error", "warning", "info", "hint"];
  out.push({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    infos: report.issues.numInfos,
    hints: report.issues.numHints,
    messages: report.issues.messages.map((m) => ({
      code: m.code, severity: severity[m.severity], pointer: m.pointer, message: m.message,
    })),
  });
}
console.log(JSON.stringify(out));
