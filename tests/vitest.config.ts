import { defineConfig } from 'vitest/config';

// Unit tests of the web code (Node environment, the real WASM build).
export default defineConfig({
  test: {
    root: '.',
    include: ['tests/web/**/*.test.ts'],
    environment: 'node',
    globalSetup: ['tests/web/global-setup.ts'],
    testTimeout: 30_000,
  },
});
