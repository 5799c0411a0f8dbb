// Validates .glb/.gltf files with the Khronos glTF validator.
// Usage: node validate.mjs FILE...   Prints each report's messages; exits 1 when any file has
// errors (or cannot be read), 0 otherwise. Warnings and infos are printed but do not fail.
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

let failed = false;
for (const file of process.argv.slice(2)) {
  try {
    const bytes = new Uint8Array(await readFile(file));
    const report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      maxIssues: 0,
      externalResourceFunction: (uri) =>
        readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then(
          (b) => new Uint8Array(b),
        ),
    });
    const { numErrors, numWarnings, numInfos, messages } = report.issues;
    console.log(`${file}: ${numErrors} error(s), ${numWarnings} warning(s), ${numInfos} info(s)`);
    for (const m of messages) {
      const sev = ["error", "warning", "info", "hint"][m.severity] ?? m.severity;
      console.log(`  ${sev} ${m.code} ${m.pointer ?? ""}: ${m.message}`);
    }
    if (numErrors > 0) failed = true;
  } catch (e) {
    console.log(`${file}: cannot validate: ${e}`);
    failed = true;
  }
}
process.exit(failed ? 1 : 0);
