import { defineConfig } from 'vitest/config';

// End-to-end tests: the real app served by Vite, in headless Debian Chromium.
export default defineConfig({
  test: {
    root: '.',
    include: ['tests/e2e/**/*.e2e.test.ts'],
    // Fails any test during which the page broke its security policy (CSP, other origins).
    setupFiles: ['tests/e2e/policy-guard.ts'],
    globalSetup: ['tests/e2e/global-setup.ts'],
    environment: 'node',
    testTimeout: 120_000,
    hookTimeout: 120_000,
    fileParallelism: false,
    // A browser test on a 2-core machine can miss an input event while the page is busy; one
    // retry keeps such a miss from failing CI, and a real failure still fails twice.
    retry: 1,
  },
});
