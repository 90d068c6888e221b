// Validate a glTF or GLB file with the Khronos glTF validator; prints its issue counts as JSON.
import validator from 'gltf-validator';
import fs from 'fs';

const data = new Uint8Array(fs.readFileSync(process.argv[2]));
const report = await validator.validateBytes(data);
console.log(JSON.stringify({
  errors: report.issues.numErrors,
  warnings: report.issues.numWarnings,
  messages: report.issues.messages.filter((m) => m.severity <= 1),
}));
