//! Reading a data CSV in blocks: a reader thread, pieces parsed by two threads in turn (a file
//! that fits one block is read whole by the calling thread).

use super::{
    ArrayGeometry, BLOCK, DataLayout, Error, LineMap, MAX_LINE, Parsed, Path, Readings, is_skipped,
    line_end, require_column, strip_cr,
};

/// [`read_data`](super::read_data) from any reader (`path` is used in messages only).
///
/// # Errors
/// As [`read_data`](super::read_data).
pub fn read_data_from<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
) -> Result<Readings, Error> {
    read_data_sized(reader, path, geometry, 0)
}

/// [`read_data_from`] with the total size in bytes when known (0 if not), to reserve the output once.
pub(super) fn read_data_sized<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
) -> Result<Readings, Error> {
    read_data_blocks(reader, path, geometry, size, BLOCK, PARALLEL_BLOCK)
}

/// The block reader behind [`read_data`](super::read_data), with the block size and the smallest block parsed by
/// two threads as parameters (tests use tiny blocks to exercise every boundary).
///
/// A file of known `size` below one block is read whole, here. Otherwise a reader thread reads
/// the file ahead in blocks (straight into reused buffers); each block's
/// complete lines are parsed by two threads taking pieces of it in turn ([`Rows::parse`]), and
/// the incomplete last line is carried to the next block.
pub(super) fn read_data_blocks<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    block_size: usize,
    parallel_from: usize,
) -> Result<Readings, Error> {
    if size > 0 && size < block_size {
        // A file that fits one block (a season's impact records, ~100 KB) is read here, whole,
        // into a buffer of its size: a reader thread and megabytes of zero-filled blocks per
        // record would cost more than the read.
        let mut reader = reader;
        let mut whole = Vec::with_capacity(size + 1);
        reader
            .read_to_end(&mut whole)
            .map_err(|e| Error::io(path, &e))?;
        let blocks = Blocks::Whole(std::cell::Cell::new((!whole.is_empty()).then_some(whole)));
        return parse_blocks(blocks, path, geometry, size, parallel_from);
    }
    std::thread::scope(|s| {
        let blocks = Blocks::spawn(s, reader, block_size).map_err(|e| Error::io(path, &e))?;
        parse_blocks(blocks, path, geometry, size, parallel_from)
    })
}

/// Blocks of the file: read ahead by a thread, buffers returned to it for reuse, or the whole
/// file read at once.
enum Blocks {
    Thread {
        rx: std::sync::mpsc::Receiver<std::io::Result<Vec<u8>>>,
        back: std::sync::mpsc::Sender<Vec<u8>>,
    },
    Whole(std::cell::Cell<Option<Vec<u8>>>),
}

impl Blocks {
    fn spawn<'s, R: std::io::Read + Send + 's>(
        s: &'s std::thread::Scope<'s, '_>,
        mut reader: R,
        block_size: usize,
    ) -> std::io::Result<Self> {
        let (tx, rx) = std::sync::mpsc::sync_channel(2);
        let (back, returned) = std::sync::mpsc::channel::<Vec<u8>>();
        std::thread::Builder::new().spawn_scoped(s, move || {
            loop {
                let mut v = returned.try_recv().unwrap_or_default();
                // A reused buffer is zero-filled only past what it held before.
                v.resize(block_size, 0);
                let mut n = 0;
                let result = loop {
                    if n == v.len() {
                        break Ok(());
                    }
                    match reader.read(&mut v[n..]) {
                        Ok(0) => break Ok(()),
                        Ok(k) => n += k,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => break Err(e),
                    }
                };
                v.truncate(n);
                let last = n < block_size || result.is_err();
                let sent = match result {
                    Ok(()) if n > 0 => tx.send(Ok(v)),
                    Ok(()) => Ok(()),
                    Err(e) => tx.send(Err(e)),
                };
                if last || sent.is_err() {
                    break;
                }
            }
        })?;
        Ok(Self::Thread { rx, back })
    }

    /// The next block (`None` at the end of the file).
    fn next(&self) -> Option<std::io::Result<Vec<u8>>> {
        match self {
            Self::Thread { rx, .. } => rx.recv().ok(),
            Self::Whole(whole) => whole.take().map(Ok),
        }
    }

    fn give_back(&self, v: Vec<u8>) {
        if let Self::Thread { back, .. } = self {
            let _ = back.send(v);
        }
    }
}

/// Blocks smaller than this are parsed by one thread.
const PARALLEL_BLOCK: usize = 1 << 20;

/// The parsing state across blocks: the rows so far, the next line's number, and each parsing
/// thread's buffers for the piece it parses (reused from piece to piece).
struct Rows<'a> {
    layout: DataLayout<'a>,
    out: Parsed,
    next_line: usize,
    pieces: [Parsed; 2],
    /// Blocks from this size on are parsed by two threads.
    parallel_from: usize,
}

/// The smallest piece of a block a parsing thread takes at a time.
const MIN_PIECE: usize = 64 << 10;
/// Pieces a block is cut into (at most).
const PIECES: usize = 16;

impl<'a> Rows<'a> {
    /// No rows yet: fields named `header`, `slot[f]` of field `f` (0 = t, 1 + k = channel k,
    /// `usize::MAX` = ignored), channel k scaled by `scales[k]`, the first line numbered
    /// `first_line`, blocks from `parallel_from` bytes parsed by two threads.
    fn new(
        path: &'a Path,
        header: Vec<String>,
        slot: Vec<usize>,
        scales: Vec<f64>,
        first_line: usize,
        parallel_from: usize,
    ) -> Self {
        let last_needed = slot.iter().rposition(|&s| s != usize::MAX).unwrap_or(0);
        Self {
            layout: DataLayout {
                path,
                header,
                slot,
                last_needed,
                channels: scales.len(),
                scales,
            },
            out: Parsed::default(),
            next_line: first_line,
            pieces: [Parsed::default(), Parsed::default()],
            parallel_from,
        }
    }

    /// Parses complete lines (`bytes` ends at a line end or the end of the file).
    ///
    /// A large block is cut into pieces at line ends; two threads take the pieces in order as
    /// they are free, parse each into their own buffers (line numbers relative to the piece) and
    /// take turns appending them to the rows, in order, shifting the line numbers by the lines
    /// before. While one appends, the other parses: no thread waits for a half that happened to
    /// be slower, and the first error in the file is the one reported.
    fn parse(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if bytes.len() < self.parallel_from {
            let prev = self.out.t.last().copied().unwrap_or(f64::NEG_INFINITY);
            self.next_line += self
                .layout
                .parse_into(bytes, self.next_line, &mut self.out, prev)?;
            return Ok(());
        }
        let target = (bytes.len() / PIECES).max(MIN_PIECE.min(self.parallel_from));
        let mut cuts = vec![0];
        let mut at = 0;
        while at < bytes.len() {
            let from = (at + target).min(bytes.len());
            at = (line_end(bytes, from) + 1).min(bytes.len());
            cuts.push(at);
        }
        let Self {
            layout,
            out,
            next_line,
            pieces: [first, second],
            ..
        } = self;
        // The rows so far and the next line's number, which the pieces are shifted by.
        let mut appended = (out, *next_line);
        let result = crate::ordered::in_order(
            cuts.len() - 1,
            &mut appended,
            [first, second],
            |i, local: &mut Parsed| {
                local.clear();
                layout.parse_into(&bytes[cuts[i]..cuts[i + 1]], 0, local, f64::NEG_INFINITY)
            },
            |(out, next_line), parsed, local| {
                let offset = *next_line;
                let lines = parsed.map_err(|e| e.shift_line(offset))?;
                if let (Some(&first), Some(&last)) = (local.t.first(), out.t.last())
                    && first <= last
                {
                    let line = local.rows.line(0).map_or(offset, |l| l + offset);
                    return Err(layout.not_increasing(line, first, last));
                }
                let samples = out.t.len();
                out.rows.extend_shifted(&local.rows, samples, offset);
                out.t.extend_from_slice(&local.t);
                out.values.extend_from_slice(&local.values);
                *next_line += lines;
                Ok(())
            },
        );
        *next_line = appended.1;
        result
    }
}

/// The bytes read until the header and where they stand: the data after the header start at
/// `pos` of `bytes`, `eof` when the file ended there, `line_no` the header's line (also
/// `header_line`), `header` its fields trimmed.
struct Head {
    bytes: Vec<u8>,
    pos: usize,
    eof: bool,
    line_no: usize,
    header: Vec<String>,
    header_line: usize,
}

/// The header: the first non-comment, non-blank line (whole lines gathered from `blocks` until
/// there is one).
fn read_head(blocks: &Blocks, path: &Path) -> Result<Head, Error> {
    let io = |e: std::io::Error| Error::io(path, &e);
    let mut head: Vec<u8> = Vec::new();
    let mut line_no = 0usize;
    let mut pos = 0;
    let mut eof = false;
    loop {
        let Some(nl) = head[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|i| pos + i)
            .or(if eof && pos < head.len() {
                Some(head.len())
            } else {
                None
            })
        else {
            if eof {
                return Err(Error::csv(
                    path,
                    line_no.max(1),
                    None,
                    "empty file: no header line",
                ));
            }
            if head.len() - pos > MAX_LINE {
                return Err(Error::csv(
                    path,
                    line_no + 1,
                    None,
                    "header line longer than 256 MB",
                ));
            }
            match blocks.next() {
                Some(block) => {
                    let block = block.map_err(io)?;
                    if head.is_empty() {
                        head = block;
                    } else {
                        head.extend_from_slice(&block);
                        blocks.give_back(block);
                    }
                }
                None => eof = true,
            }
            continue;
        };
        line_no += 1;
        let mut line = strip_cr(&head[pos..nl]);
        if line_no == 1 {
            // A UTF-8 byte-order mark (Excel writes one) is not part of the first column's name.
            line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
        }
        pos = (nl + 1).min(head.len());
        if !is_skipped(line) {
            let text = std::str::from_utf8(line)
                .map_err(|_| Error::csv(path, line_no, None, "header is not valid UTF-8 text"))?;
            return Ok(Head {
                header: text.split(',').map(|s| s.trim().to_owned()).collect(),
                header_line: line_no,
                bytes: head,
                pos,
                eof,
                line_no,
            });
        }
    }
}

/// The data CSV from its `blocks` (the file is `size` bytes; row blocks past `parallel_from`
/// bytes parsed by two threads): its header, the array's columns found in it, the rows fed
/// block by block with the incomplete last line carried, then the readings.
fn parse_blocks(
    blocks: Blocks,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    parallel_from: usize,
) -> Result<Readings, Error> {
    let io = |e: std::io::Error| Error::io(path, &e);
    let Head {
        bytes: head,
        pos,
        eof,
        line_no,
        header,
        header_line,
    } = read_head(&blocks, path)?;
    let find = |name: &str| require_column(&header, name, path, header_line);
    let mut slot = vec![usize::MAX; header.len()];
    slot[find("t")?] = 0;
    let columns = geometry.columns();
    let rate_columns = geometry.rate_columns();
    for (ch, c) in columns.iter().chain(&rate_columns).enumerate() {
        slot[find(c)?] = 1 + ch;
    }
    let (k_acc, k_rate) = (columns.len(), rate_columns.len());
    let mut scales = vec![geometry.acceleration_scale(); k_acc];
    scales.resize(k_acc + k_rate, geometry.rate_scale());
    let mut rows = Rows::new(path, header, slot, scales, line_no + 1, parallel_from);
    // The incomplete last line of the bytes seen so far.
    let mut carry: Vec<u8> = Vec::new();
    let mut reserved = false;
    let mut feed = |rows: &mut Rows<'_>, data: &[u8], eof: bool| -> Result<(), Error> {
        let mut data = data;
        if !carry.is_empty() {
            match data.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    carry.extend_from_slice(&data[..=i]);
                    data = &data[i + 1..];
                    rows.parse(&carry)?;
                    carry.clear();
                }
                None => {
                    carry.extend_from_slice(data);
                    if carry.len() > MAX_LINE {
                        return Err(Error::csv(
                            path,
                            rows.next_line,
                            None,
                            "line longer than 256 MB",
                        ));
                    }
                    if eof {
                        rows.parse(&carry)?;
                        carry.clear();
                    }
                    return Ok(());
                }
            }
        }
        let end = if eof {
            data.len()
        } else {
            data.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
        };
        carry.extend_from_slice(&data[end..]);
        rows.parse(&data[..end])?;
        if !reserved && size > 0 && !eof && end > 0 {
            // Reserve for the whole file from the first block's density of rows (+5 %).
            reserved = true;
            let est = (size as f64 / end as f64 * rows.out.t.len() as f64 * 1.05) as usize;
            rows.out.t.reserve(est.saturating_sub(rows.out.t.len()));
            rows.out
                .values
                .reserve((est * (k_acc + k_rate)).saturating_sub(rows.out.values.len()));
        }
        Ok(())
    };
    if !eof {
        feed(&mut rows, &head[pos..], false)?;
        blocks.give_back(head);
        while let Some(block) = blocks.next() {
            let block = block.map_err(io)?;
            feed(&mut rows, &block, false)?;
            blocks.give_back(block);
        }
        feed(&mut rows, &[], true)?;
    } else {
        feed(&mut rows, &head[pos..], true)?;
    }
    let Parsed {
        t,
        values,
        rows: lines,
    } = rows.out;
    assemble(geometry, t, values, k_rate, path.to_owned(), lines).map_err(|e| {
        Error::io(
            path,
            &std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        )
    })
}

/// Every reader's last step: the readings of its parsed rows (`values` sample-major, the
/// accelerometer columns then `k_rate` rate columns) — the rate columns split into their own
/// readings, the file and its lines attached. The readings stay raw: the array's gains and
/// offsets are the pipeline's to apply. A readings' inconsistency comes back as text, for the reader to name its file.
pub(crate) fn assemble(
    geometry: &ArrayGeometry,
    t: Vec<f64>,
    values: Vec<f64>,
    k_rate: usize,
    source: std::path::PathBuf,
    lines: LineMap,
) -> Result<Readings, String> {
    let k_acc = geometry.len();
    let (values, rates) = if k_rate > 0 {
        split_channels(&values, k_acc, k_rate)
    } else {
        (values, Vec::new())
    };
    Readings::new(t, values, k_acc)
        .and_then(|r| r.with_rates(rates, k_rate))
        .map(|r| r.from_file(source, lines))
        .map_err(|e| e.to_string())
}

/// Sample-major rows of `a + b` values split into rows of the first `a` and rows of the last `b`.
fn split_channels(values: &[f64], a: usize, b: usize) -> (Vec<f64>, Vec<f64>) {
    let n = values.len() / (a + b).max(1);
    let (mut first, mut second) = (Vec::with_capacity(n * a), Vec::with_capacity(n * b));
    for row in values.chunks_exact(a + b) {
        first.extend_from_slice(&row[..a]);
        second.extend_from_slice(&row[a..]);
    }
    (first, second)
}

/// The data rows of a file already in memory (`bytes`, its lines from `first_line` on, ending at
/// a line end or the file's end) as the data CSV reads them, for another format's reader: the
/// fields named `header`, `slot[f]` of field `f` (0 = t, 1 + k = channel k, `usize::MAX` =
/// ignored), each channel scaled by `scales[k]`. Large parts parsed by two threads; times
/// strictly increasing. Returns the times, the sample-major values and the line of each row.
pub(crate) fn parse_rows(
    path: &Path,
    header: Vec<String>,
    slot: Vec<usize>,
    scales: Vec<f64>,
    bytes: &[u8],
    first_line: usize,
) -> Result<(Vec<f64>, Vec<f64>, LineMap), Error> {
    let mut rows = Rows::new(path, header, slot, scales, first_line, PARALLEL_BLOCK);
    rows.parse(bytes)?;
    let Parsed { t, values, rows } = rows.out;
    Ok((t, values, rows))
}
