import { defineConfig } from "vite";

// Relative asset paths: the page is served by `quadfmu view` from viewer/dist, offline.
export default defineConfig({
  base: "./",
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 2000 },
  test: { include: ["tests/unit/**/*.test.ts"] },
});
