// Validates glTF/GLB files with the Khronos glTF-Validator; prints one JSON line per file:
// {"file", "errors", "warnings", "messages": [first error/warning codes]}.
// Usage: node tools/gltf_validate.mjs FILE...   (NODE_PATH must reach the gltf-validator package)
import { createRequire } from "module";
import { readFileSync } from "fs";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

for (const file of process.argv.slice(2)) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), { maxIssues: 50 });
  const issues = report.issues;
  const messages = issues.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer ?? ""} ${m.message}`);
  console.log(JSON.stringify({ file, errors: issues.numErrors, warnings: issues.numWarnings, messages: messages.slice(0, 10) }));
}
