//! The 1 kHz runtime over iceoryx2 (issue: export and runtime). Not built yet.
