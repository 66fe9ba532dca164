//! Modules on one clock: each module's time mapped onto one time base, from time-sync beacons
//! over the link ([`clock_fit`]) or, for modules that logged alone, from a sync event recorded by
//! all of them (taps of the modules held together, a jump: [`sync_event`]);
//! [`session_alignment`] chooses, per module, what a session's alignment rests on.
//! docs/protocol.md ("Time sync") and docs/app.md (the session summary) describe them.

pub mod clock_fit;
pub mod session_alignment;
pub mod sync_event;
