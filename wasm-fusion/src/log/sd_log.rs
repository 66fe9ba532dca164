//! Log files in the module's format (docs/protocol.md, "SD log files"): the link's frames after
//! a header of LOG_START, DEVICE_INFO and CALIBRATION. The same reader takes the app's own
//! recordings of live streams, which may hold several modules (node ids) in one file.
//!
//! Damaged files are read as far as they can be: every frame that decodes is kept, and the
//! report says how many bytes were skipped, where, and why.

use crate::protocol::frame::MAX_ENCODED_LEN;
use crate::protocol::messages::{Calibration, DeviceInfo, LogStart, Sample, Status};
use crate::protocol::{DecodeStats, Decoded, Decoder, Message};

/// Samples of one module, as flat arrays (raw counts as recorded).
#[derive(Clone, Debug, Default)]
pub struct NodeSamples {
    pub node_id: u8,
    /// Device time, µs since boot.
    pub t_us: Vec<u64>,
    /// Raw counts, interleaved x, y, z.
    pub acc_counts: Vec<i16>,
    pub gyr_counts: Vec<i16>,
    pub mag_counts: Vec<i16>,
    /// 0.01 °C.
    pub temp_cdeg: Vec<i16>,
    /// On-board orientation, sensor-to-NWU, 4 per sample.
    pub onboard_wxyz: Vec<f32>,
    /// SAMPLE flags (docs/protocol.md).
    pub flags: Vec<u16>,
    /// The counts, temperatures, on-board orientations and flags above start at this sample: a
    /// log converted while it is read lets go of those it converted (`drop_counts`); `t_us` is whole.
    pub counts_from: usize,
    /// Time-sync pairs the module logged or answered (docs/protocol.md, "Time sync"): host µs,
    /// device µs (on the same axis as `t_us`, restarts included).
    pub time_sync: Vec<(u64, u64)>,
    /// Frames missing according to the device's frame counter (lost before they were written).
    pub seq_gaps: u32,
    pub(crate) last_seq: Option<u8>,
    /// Times the module's clock started again during the file (it was switched off and on, or
    /// rebooted, while a live recording went on): device time went backwards.
    pub restarts: u32,
    /// Added to the device time after a restart, µs, so that the time axis keeps going forwards.
    pub(crate) time_offset_us: u64,
    /// `seq_gaps` at the last SAMPLE: a restart also restarts the frame counter, and the jump
    /// is not frames lost.
    pub(crate) seq_gaps_at_last_sample: u32,
    /// The last step between two samples with no frame lost between them, µs: the sample period,
    /// to tell how many times the 8-bit frame counter went round during a long loss.
    pub(crate) period_us: u64,
}

/// The gap a restart leaves in a node's time axis, µs. Its real length is unknown (the device
/// clock started again); longer than the filters' 1 s limit, so the step is flagged `time_gap`.
pub const RESTART_GAP_US: u64 = 2_000_000;

/// The longest loss whose frames are counted from the time step when the 8-bit frame counter
/// went round, µs (10 min).
const MAX_COUNTED_LOSS_US: u64 = 600_000_000;

impl NodeSamples {
    pub fn len(&self) -> usize {
        self.t_us.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_us.is_empty()
    }

    /// Let go of the counts (and temperatures, on-board orientations, flags) of every sample so far:
    /// they were converted to physical units (`SensorModels::apply_from`).
    pub fn drop_counts(&mut self) {
        self.counts_from = self.len();
        for v in [&mut self.acc_counts, &mut self.gyr_counts, &mut self.mag_counts, &mut self.temp_cdeg] {
            v.clear();
        }
        self.onboard_wxyz.clear();
        self.flags.clear();
    }

    /// Follow the module's frame counter (SAMPLE and STATUS frames share it).
    fn note_seq(&mut self, seq: u8) {
        if let Some(last) = self.last_seq {
            self.seq_gaps = self.seq_gaps.saturating_add(u32::from(seq.wrapping_sub(last).wrapping_sub(1)));
        }
        self.last_seq = Some(seq);
    }

    fn push(&mut self, seq: u8, s: &Sample) {
        let mut t_us = s.t_us.saturating_add(self.time_offset_us);
        if let Some(&last) = self.t_us.last() {
            if t_us < last {
                self.restarts += 1;
                t_us = last.saturating_add(RESTART_GAP_US);
                self.time_offset_us = t_us - s.t_us; // t_us > last > s.t_us + old offset ≥ s.t_us
                self.seq_gaps = self.seq_gaps_at_last_sample;
                self.last_seq = None;
            }
        }
        let gaps_before = self.seq_gaps;
        self.note_seq(seq);
        if let Some(&last) = self.t_us.last() {
            let lost = self.seq_gaps - gaps_before;
            let step_us = t_us - last;
            // The counter only knows the loss modulo 256 frames; the time step knows it roughly.
            // Whole turns of the counter missing from the count are added. Only where the counter
            // shows a loss: without one the samples may have paused (a stopped stream still sends
            // STATUS), and an exact multiple of 256 frames lost stays unseen. A step longer than
            // MAX_COUNTED_LOSS_US is not counted in turns (a damaged time stamp, or the module off).
            let turns = if lost > 0 && self.period_us > 0 && step_us <= MAX_COUNTED_LOSS_US {
                let by_time = (step_us as f64 / self.period_us as f64).round() - 1.0;
                ((by_time - f64::from(lost)) / 256.0).round().max(0.0) as u32
            } else {
                0
            };
            if turns > 0 {
                self.seq_gaps = self.seq_gaps.saturating_add(turns.saturating_mul(256));
            } else if lost == 0 {
                self.period_us = step_us;
            }
        }
        self.seq_gaps_at_last_sample = self.seq_gaps;
        self.t_us.push(t_us);
        self.acc_counts.extend_from_slice(&s.acc);
        self.gyr_counts.extend_from_slice(&s.gyr);
        self.mag_counts.extend_from_slice(&s.mag);
        self.temp_cdeg.push(s.temp_cdeg);
        self.onboard_wxyz.extend_from_slice(&s.quat_wxyz);
        self.flags.push(s.flags);
    }
}

/// A stretch of the file that did not decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SkippedRange {
    /// Byte offset of the first byte skipped.
    pub offset: usize,
    pub len: usize,
}

/// What was read and what was not.
#[derive(Clone, Debug, Default)]
pub struct LogReport {
    pub bytes_total: usize,
    pub bytes_skipped: usize,
    /// Damaged stretches (adjacent damaged frames merged), in file order; at most
    /// [`MAX_REPORTED_RANGES`] are kept, `bytes_skipped` counts all.
    pub skipped: Vec<SkippedRange>,
    /// Decoder counters (frames, and drops by reason).
    pub stats: DecodeStats,
    /// Frames that decoded but do not belong in a log (commands, ACKs, …).
    pub ignored_frames: u32,
    /// The file ends inside a frame (a power cut, or a copy cut short).
    pub truncated_tail: bool,
    /// The file held more samples than the reader keeps (`MAX_LOG_SAMPLES`): reading stopped at
    /// this byte offset (the first frame not kept).
    pub stopped_at: Option<usize>,
}

pub const MAX_REPORTED_RANGES: usize = 1000;

/// Samples a log reader keeps, all modules together: ≈ 23 h of one module at 100 Hz, ≈ 450 MB of
/// log. Samples, physical units and an orientation track take ≈ 140 bytes each in WASM memory,
/// so this stays near 1.1 GB of the browser's 4 GB limit for WASM; a larger file is opened up to
/// here and the rest is reported as not read, instead of the tab running out of memory.
pub const MAX_LOG_SAMPLES: usize = 8_000_000;

/// A whole log file.
#[derive(Clone, Debug, Default)]
pub struct LogFile {
    pub log_start: Option<LogStart>,
    pub device_info: Option<DeviceInfo>,
    /// The calibration in force when logging started.
    pub calibration: Option<Calibration>,
    /// Samples per module, in order of first appearance.
    pub nodes: Vec<NodeSamples>,
    /// STATUS frames (battery, SD state, drops) in file order.
    pub status: Vec<Status>,
    pub report: LogReport,
}

impl LogFile {
    pub fn sample_count(&self) -> usize {
        self.nodes.iter().map(|n| n.len()).sum()
    }
}

/// Does this look like a log file (first frame decodes)? Used to tell logs from CSV.
pub fn looks_like_log(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(512)];
    head.first() == Some(&0x00)
        && Decoder::decode_all(head)
            .0
            .iter()
            .any(|d| matches!(d.message, Message::LogStart(_) | Message::DeviceInfo(_) | Message::Sample(_)))
}

/// Bytes at the start of a log file that hold its LOG_START (the first frame: 3 + 16 bytes
/// framed); a reader of the session id needs no more of the file.
pub const SESSION_ID_HEAD_LEN: usize = 512;

/// The `session_id` of a log file's LOG_START (docs/protocol.md, "Sessions"), from the file's
/// first [`SESSION_ID_HEAD_LEN`] bytes: `None` when they hold no LOG_START (not a module's log:
/// a CSV, a live recording of the app, a damaged head), `Some(0)` for a file of a plain
/// `start_log` or of firmware before revision 1.
pub fn session_id_of(head: &[u8]) -> Option<u32> {
    let head = &head[..head.len().min(SESSION_ID_HEAD_LEN)];
    Decoder::decode_all(head).0.iter().find_map(|d| match d.message {
        Message::LogStart(l) => Some(l.session_id),
        _ => None,
    })
}

/// Read a whole log file. Never fails: an empty or foreign file gives an empty result whose
/// report says that nothing decoded; the caller decides how to tell the user.
pub fn read(bytes: &[u8]) -> LogFile {
    let mut reader = LogReader::new();
    reader.push(bytes);
    reader.finish()
}

/// Reads a log file in chunks of any size (so a large file never has to be in memory twice).
#[derive(Debug, Default)]
pub struct LogReader {
    log: LogFile,
    decoder: Decoder,
    out: Vec<Decoded>,
    /// Start of the block not yet closed by a delimiter (kept up to one frame's length).
    pending: Vec<u8>,
    pending_offset: usize,
    pending_len: usize,
    /// Bytes pushed so far.
    offset: usize,
    /// Node id of the last SAMPLE or STATUS frame.
    last_node: Option<u8>,
    /// Samples kept so far (all nodes), and at most.
    samples: usize,
    sample_limit: usize,
    /// The sample budget is spent: further bytes are counted, not decoded.
    full: bool,
}

impl LogReader {
    pub fn new() -> Self {
        Self::with_sample_limit(MAX_LOG_SAMPLES)
    }

    /// A reader that keeps at most `limit` samples (tests; the app uses `MAX_LOG_SAMPLES`).
    pub fn with_sample_limit(limit: usize) -> Self {
        Self { out: Vec::with_capacity(1), sample_limit: limit, ..Default::default() }
    }

    /// What was decoded so far (the header frames, each node's samples), to convert a file read
    /// in chunks as it comes and let go of what was converted (`NodeSamples::drop_counts`).
    pub fn log_so_far_mut(&mut self) -> &mut LogFile {
        &mut self.log
    }

    /// Bytes pushed so far.
    pub fn bytes_read(&self) -> usize {
        self.offset
    }

    /// `MAX_LOG_SAMPLES` were read: pushing more bytes does nothing but count them.
    pub fn is_full(&self) -> bool {
        self.full
    }

    pub fn push(&mut self, chunk: &[u8]) {
        if self.full {
            self.offset += chunk.len();
            return;
        }
        let mut start = 0;
        while start < chunk.len() && !self.full {
            let Some(p) = memchr::memchr(0, &chunk[start..]) else {
                self.hold(start, &chunk[start..]);
                break;
            };
            let end = start + p + 1;
            if self.pending_len == 0 {
                self.block(self.offset + start, end - start, &chunk[start..end]);
            } else {
                self.hold(start, &chunk[start..end]);
                let (offset, len) = (self.pending_offset, self.pending_len);
                let block = std::mem::take(&mut self.pending);
                self.block(offset, len, &block);
                self.pending = block;
                self.pending.clear();
                self.pending_len = 0;
            }
            start = end;
        }
        self.offset += chunk.len();
    }

    /// The file is complete: what is still pending is a frame cut short.
    pub fn finish(mut self) -> LogFile {
        if self.pending_len > 0 && !self.full {
            self.log.report.truncated_tail = true;
            skip(&mut self.log.report, self.pending_offset, self.pending_len);
        }
        self.log.report.bytes_total = self.offset;
        self.log.report.stats = self.decoder.stats;
        self.log
    }

    /// Keep the start of an unfinished block; past one frame's length the rest only counts
    /// (the decoder drops such a block as oversize when its delimiter comes).
    fn hold(&mut self, start_in_chunk: usize, bytes: &[u8]) {
        if self.pending_len == 0 {
            self.pending_offset = self.offset + start_in_chunk;
        }
        let room = (MAX_ENCODED_LEN + 1).saturating_sub(self.pending.len());
        self.pending.extend_from_slice(&bytes[..bytes.len().min(room)]);
        if bytes.len() > room && bytes.last() == Some(&0) {
            self.pending.push(0); // keep the delimiter of a capped block
        }
        self.pending_len += bytes.len();
    }

    /// Decode one delimited block (`len` bytes of the file at `offset`).
    fn block(&mut self, offset: usize, len: usize, bytes: &[u8]) {
        let errors_before = self.decoder.stats.errors();
        self.out.clear();
        self.decoder.push(bytes, &mut self.out);
        if self.decoder.stats.errors() != errors_before {
            skip(&mut self.log.report, offset, len);
        }
        let log = &mut self.log;
        for d in &self.out {
            // Every frame a module sends advances its frame counter. Frames without a node id
            // (CALIBRATION, ACK, …; answers in a recorded live session) count for the module
            // heard last, so they do not show as lost samples.
            match &d.message {
                Message::Sample(s) => {
                    if self.samples == self.sample_limit {
                        self.full = true;
                        log.report.stopped_at = Some(offset);
                        return;
                    }
                    self.samples += 1;
                    self.last_node = Some(s.node_id);
                    node(&mut log.nodes, s.node_id).push(d.seq, s)
                }
                Message::Status(s) => {
                    self.last_node = Some(s.node_id);
                    node(&mut log.nodes, s.node_id).note_seq(d.seq);
                    log.status.push(*s);
                }
                Message::TimeSync(t) => {
                    // A module's own file: its DEVICE_INFO names it before any sample.
                    if let Some(id) = self.last_node.or(log.device_info.map(|i| i.node_id)) {
                        let n = node(&mut log.nodes, id);
                        n.note_seq(d.seq);
                        n.time_sync.push((t.host_t_us, t.t_us.saturating_add(n.time_offset_us)));
                    } else {
                        log.report.ignored_frames += 1;
                    }
                }
                other => {
                    match other {
                        Message::DeviceInfo(i) => log.device_info = log.device_info.or(Some(*i)),
                        Message::Calibration { block, .. } => log.calibration = log.calibration.or(Some(*block)),
                        Message::LogStart(l) => log.log_start = log.log_start.or(Some(*l)),
                        _ => log.report.ignored_frames += 1,
                    }
                    if let Some(id) = self.last_node {
                        if let Some(n) = log.nodes.iter_mut().find(|n| n.node_id == id) {
                            n.note_seq(d.seq);
                        }
                    }
                }
            }
        }
    }
}

fn node(nodes: &mut Vec<NodeSamples>, id: u8) -> &mut NodeSamples {
    let i = match nodes.iter().position(|n| n.node_id == id) {
        Some(i) => i,
        None => {
            nodes.push(NodeSamples { node_id: id, ..Default::default() });
            nodes.len() - 1
        }
    };
    &mut nodes[i]
}

fn skip(report: &mut LogReport, offset: usize, len: usize) {
    report.bytes_skipped += len;
    let ranges = &mut report.skipped;
    match ranges.last_mut() {
        Some(last) if last.offset + last.len == offset => last.len += len,
        _ => {
            if ranges.len() < MAX_REPORTED_RANGES {
                ranges.push(SkippedRange { offset, len });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::encode;
    use crate::protocol::messages::Reply;
    use crate::testkit::protocol_examples;

    /// A small log: header, then `n` samples of node 2 with one STATUS.
    pub(crate) fn synthetic_log(n: usize) -> Vec<u8> {
        let mut bytes = vec![0u8];
        let mut seq = 0u8;
        let mut put = |m: Message, bytes: &mut Vec<u8>| {
            bytes.extend(encode(&m, seq));
            seq = seq.wrapping_add(1);
        };
        put(
            Message::LogStart(LogStart { log_format: 1, file_no: 7, t_us: 1_000_000, rate_hz: 100, session_id: 0 }),
            &mut bytes,
        );
        put(Message::DeviceInfo(protocol_examples::device_info()), &mut bytes);
        put(Message::Calibration { reply: Reply::NONE, block: Calibration::identity() }, &mut bytes);
        for i in 0..n {
            let mut s = protocol_examples::sample();
            s.node_id = 2;
            s.t_us = 1_000_000 + 10_000 * i as u64;
            put(Message::Sample(s), &mut bytes);
        }
        bytes
    }

    #[test]
    fn reads_header_and_samples() {
        let bytes = synthetic_log(50);
        assert!(looks_like_log(&bytes));
        let log = read(&bytes);
        assert_eq!(log.log_start.unwrap().file_no, 7);
        assert!(log.device_info.is_some() && log.calibration.is_some());
        assert_eq!(log.nodes.len(), 1);
        assert_eq!(log.nodes[0].node_id, 2);
        assert_eq!(log.nodes[0].len(), 50);
        assert_eq!(log.nodes[0].seq_gaps, 0);
        assert_eq!(log.report.bytes_skipped, 0);
        assert!(!log.report.truncated_tail);
    }

    #[test]
    fn damage_is_located_and_the_rest_is_kept() {
        let mut bytes = synthetic_log(100);
        let clean = read(&bytes);
        // Flip a bit in the middle, cut the tail inside a frame, and insert garbage.
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x10;
        bytes.truncate(bytes.len() - 20);
        let garbage_at = bytes.len() / 4;
        bytes.splice(garbage_at..garbage_at, [0x55u8; 37]);
        let log = read(&bytes);
        let kept = log.nodes[0].len();
        assert!(kept >= 100 - 4 && kept < clean.nodes[0].len(), "kept {kept}");
        assert!(log.report.truncated_tail);
        assert!(log.report.bytes_skipped >= 37);
        assert!(log.report.skipped.iter().any(|r| r.offset <= garbage_at && garbage_at < r.offset + r.len));
        assert!(log.nodes[0].seq_gaps >= 2, "lost frames show as sequence gaps");
    }

    #[test]
    fn chunked_reading_gives_the_same_result() {
        let mut bytes = synthetic_log(300);
        bytes[4000] ^= 0x20;
        bytes.splice(9000..9000, [0x77u8; 700]); // a run longer than any frame
        bytes.truncate(bytes.len() - 7);
        let whole = read(&bytes);
        for chunk in [1, 7, 64, 211, 4096] {
            let mut r = LogReader::new();
            for c in bytes.chunks(chunk) {
                r.push(c);
            }
            let part = r.finish();
            assert_eq!(part.nodes[0].t_us, whole.nodes[0].t_us, "chunk {chunk}");
            assert_eq!(part.report.skipped, whole.report.skipped, "chunk {chunk}");
            assert_eq!(part.report.stats, whole.report.stats, "chunk {chunk}");
            assert_eq!(part.report.bytes_skipped, whole.report.bytes_skipped);
            assert!(part.report.truncated_tail);
        }
        assert!(whole.report.stats.oversize >= 1);
    }

    #[test]
    fn a_long_loss_is_counted_whole_though_the_frame_counter_went_round() {
        // 3000 samples at 100 Hz; 1066 of them (with their frame numbers) never reach the file,
        // so the counter jumps by 1066 mod 256 = 42 — the time step says how many turns it made.
        // (A loss of exactly 256·k frames leaves no trace in the counter and is not counted.)
        for (from, lost) in [(1000usize, 1066usize), (500, 255), (500, 257), (500, 3), (1700, 40_000)] {
            let mut bytes = vec![0u8];
            let mut s = protocol_examples::sample();
            for i in (0..3000 + lost).filter(|i| !(from..from + lost).contains(i)) {
                s.t_us = 1_000_000 + 10_000 * i as u64;
                bytes.extend(encode(&Message::Sample(s), i as u8));
            }
            let log = read(&bytes);
            assert_eq!(log.nodes[0].len(), 3000);
            assert_eq!(log.nodes[0].seq_gaps, lost as u32, "{lost} lost");
        }
    }

    #[test]
    fn implausible_time_steps_do_not_overflow_the_loss_count() {
        // (Found by the log_frames fuzzer.) Samples 1 µs apart, then steps of 9 min with frames
        // lost each time: the time-based count is in the billions and must saturate.
        let mut bytes = vec![0u8];
        let mut s = protocol_examples::sample();
        let mut seq = 0u8;
        for k in 0..40u64 {
            s.t_us = if k < 2 { k } else { 1 + (k - 1) * 540_000_000 };
            bytes.extend(encode(&Message::Sample(s), seq));
            seq = seq.wrapping_add(if k == 0 { 1 } else { 3 });
        }
        let log = read(&bytes);
        assert_eq!(log.nodes[0].len(), 40);
        assert!(log.nodes[0].seq_gaps >= 38 * 2);
    }

    #[test]
    fn a_module_restart_continues_the_time_axis_after_a_marked_gap() {
        // A live recording across a reboot: the second part's clock and frame counter start again.
        let first = synthetic_log(50);
        let mut second = synthetic_log(30);
        second.remove(0);
        let log = read(&[first, second].concat());
        let n = &log.nodes[0];
        assert_eq!(n.len(), 80);
        assert_eq!(n.restarts, 1);
        assert_eq!(n.seq_gaps, 0, "the restarted frame counter is not frames lost");
        assert!(n.t_us.windows(2).all(|w| w[1] > w[0]), "time keeps going forwards");
        assert_eq!(n.t_us[50] - n.t_us[49], RESTART_GAP_US);
        assert_eq!(n.t_us[51] - n.t_us[50], 10_000);
    }

    #[test]
    fn a_restart_near_the_end_of_the_clock_does_not_overflow() {
        // Seen while writing the log_frames fuzz target: device time near u64::MAX, then
        // a smaller one. The time axis stays monotonic (saturating) instead of overflowing.
        let mut bytes = vec![0u8];
        for (seq, t_us) in [(0u8, u64::MAX - 5), (1, 3), (2, 4)] {
            let mut s = protocol_examples::sample();
            s.t_us = t_us;
            bytes.extend(encode(&Message::Sample(s), seq));
        }
        let log = read(&bytes);
        let n = &log.nodes[0];
        assert_eq!(n.restarts, 1);
        assert!(n.t_us.windows(2).all(|w| w[1] >= w[0]));
    }

    #[test]
    fn a_file_over_the_sample_budget_is_read_up_to_it_and_says_where_it_stopped() {
        let bytes = synthetic_log(300);
        let whole = read(&bytes);
        for chunk in [1, 100, bytes.len()] {
            let mut r = LogReader::with_sample_limit(120);
            for c in bytes.chunks(chunk) {
                r.push(c);
            }
            assert!(r.is_full());
            let log = r.finish();
            assert_eq!(log.nodes[0].len(), 120, "chunk {chunk}");
            assert_eq!(log.nodes[0].t_us[..], whole.nodes[0].t_us[..120]);
            let at = log.report.stopped_at.expect("stopped");
            // It stopped at the 121st sample's frame: the bytes before it hold the header and 120 samples.
            assert_eq!(read(&bytes[..at]).nodes[0].len(), 120);
            assert!(!log.report.truncated_tail && log.report.bytes_skipped == 0);
            assert_eq!(log.report.bytes_total, bytes.len());
        }
        assert_eq!(read(&bytes).report.stopped_at, None);
    }

    #[test]
    fn session_id_is_read_from_the_head() {
        let mut bytes = synthetic_log(5);
        assert_eq!(session_id_of(&bytes), Some(0), "a plain start_log");
        let mut with_id = vec![0u8];
        let start = LogStart { log_format: 1, file_no: 7, t_us: 1, rate_hz: 100, session_id: 0x5EC0_0002 };
        with_id.extend(encode(&Message::LogStart(start), 0));
        with_id.extend_from_slice(&bytes[1..]);
        assert_eq!(session_id_of(&with_id[..SESSION_ID_HEAD_LEN.min(with_id.len())]), Some(0x5EC0_0002));
        assert_eq!(session_id_of(b"t_s,acc_x\n0,1\n"), None, "a CSV");
        bytes.drain(1..30); // the LOG_START cut
        assert_eq!(session_id_of(&bytes), None);
        assert_eq!(session_id_of(&[]), None);
    }

    #[test]
    fn hostile_input_never_panics() {
        assert_eq!(read(&[]).sample_count(), 0);
        assert!(!looks_like_log(b"t_s,acc_x\n"));
        let mut x = 0x1234_5678_9abc_def0u64;
        let noise: Vec<u8> = (0..100_000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        let log = read(&noise);
        assert_eq!(log.report.bytes_total, 100_000);
        assert!(log.report.bytes_skipped > 90_000);
    }
}
