// Runs the Khronos glTF-Validator on each .glb given and prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "hints", "messages": [...]}.
// Exit code 0 when every file has 0 errors and 0 warnings, 1 otherwise, 2 on usage errors.
import { readFileSync } from 'node:fs';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE.glb ...');
  process.exit(2);
}
let clean = true;
for (const file of files) {
  const bytes = new Uint8Array(readFileSync(file));
  const report = await validator.validateBytes(bytes, { maxIssues: 0, uri: file });
  const issues = report.issues;
  const messages = issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => `${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  if (issues.numErrors > 0 || issues.numWarnings > 0) clean = false;
  console.log(JSON.stringify({
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages,
  }));
}
process.exit(clean ? 0 : 1);
