// Bundle three.js and the viewer module into one minified script shipped with the Python
// package (python/anisoterrain/viz/view/viewer.min.js), with three.js's licence text at its top
// and beside it. Run by `make viewer` after `npm ci`; the output depends only on the lockfile.
import { build } from "esbuild";
import { copyFileSync, readFileSync } from "node:fs";

const out = "../python/anisoterrain/viz/view";
const three = JSON.parse(readFileSync("node_modules/three/package.json", "utf8"));
const licence = readFileSync("node_modules/three/LICENSE", "utf8").trim();
const banner = [
  "/*! anisoterrain viewer (MIT). Bundles three.js " + three.version + ", whose licence follows.",
  licence.replaceAll("*/", "* /"),
  "*/",
].join("\n");

await build({
  entryPoints: ["src/viewer.js"],
  bundle: true,
  minify: true,
  format: "iife",
  target: ["chrome100", "firefox100", "safari15"],
  legalComments: "none",
  banner: { js: banner },
  charset: "utf8",
  outfile: `${out}/viewer.min.js`,
  logLevel: "info",
});
copyFileSync("node_modules/three/LICENSE", `${out}/LICENSE-three.txt`);
