//! Preemptive on-ramp merging: safe spatiotemporal distances from tracking-error envelopes.
