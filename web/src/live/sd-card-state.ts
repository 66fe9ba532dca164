// The module's SD card state (docs/protocol.md, STATUS `sd_state` and SELF_TEST item `sd_state`) in
// the user's words: STATUS arrives named by the decoder, SELF_TEST_RESULT as the wire number, and
// both read the same in the Live tab.

/** Wire order of `sd_state` (= `protocol::messages::sd_state::NAMES` in the crate). */
const SD_STATE_NAMES = ['absent', 'idle', 'logging', 'error', 'full'] as const;

const IN_WORDS: Record<(typeof SD_STATE_NAMES)[number], string> = {
  absent: 'no SD card',
  idle: 'card idle',
  logging: 'logging',
  error: 'card error',
  full: 'card full',
};

/** `sd_state` by its name or its wire number, in words; an unknown value as itself. */
export function sdStateInWords(state: string | number): string {
  const name = typeof state === 'number' ? SD_STATE_NAMES[state] : state;
  return name !== undefined && name in IN_WORDS ? IN_WORDS[name as keyof typeof IN_WORDS] : `sd_state ${state}`;
}
