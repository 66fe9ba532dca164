//! The DfuSe file format (ST UM0391, "DfuSe File Format Specification"): a prefix, one target
//! per alternate setting of the DFU interface, each holding image elements (an address and its
//! bytes), and the 16-byte DFU suffix of the USB DFU 1.1 specification (with DfuSe's bcdDFU
//! 0x011A) whose CRC covers every byte before it. `dfu-suffix -c` and `dfu-prefix -c` (dfu-util)
//! check what [`write`] produces (firmware/test.sh).

use crate::protocol::crc::crc32;

/// The STM32 ROM bootloader's USB ids (AN3156 §4: "STM Device in DFU Mode").
pub const ST_VENDOR_ID: u16 = 0x0483;
pub const ST_DFU_PRODUCT_ID: u16 = 0xDF11;
/// bcdDFU of a DfuSe file (UM0391 §2.3: DfuSe's extension of DFU 1.1).
const DFUSE_BCD_DFU: u16 = 0x011A;
const PREFIX_LEN: usize = 11;
const TARGET_PREFIX_LEN: usize = 274;
const TARGET_NAME_LEN: usize = 255;
const SUFFIX_LEN: usize = 16;

/// One contiguous piece of the image at its address in the device's memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub address: u32,
    pub data: Vec<u8>,
}

/// The elements for one alternate setting of the DFU interface (0: internal flash on the STM32F4).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub alternate_setting: u8,
    pub name: String,
    pub elements: Vec<Element>,
}

/// A whole DfuSe file: its targets and the device the suffix names.
#[derive(Clone, Debug, PartialEq)]
pub struct DfuseFile {
    pub vendor_id: u16,
    pub product_id: u16,
    /// bcdDevice; 0xFFFF = any.
    pub device_release: u16,
    pub targets: Vec<Target>,
}

impl DfuseFile {
    /// One image for the STM32's ROM bootloader: `data` at `address` of the internal flash.
    pub fn for_st_bootloader(address: u32, data: Vec<u8>, name: &str) -> DfuseFile {
        DfuseFile {
            vendor_id: ST_VENDOR_ID,
            product_id: ST_DFU_PRODUCT_ID,
            device_release: 0xFFFF,
            targets: vec![Target {
                alternate_setting: 0,
                name: name.into(),
                elements: vec![Element { address, data }],
            }],
        }
    }
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// The file's bytes. Fails on what the format cannot hold (a name over 254 bytes, a size over 4 GiB).
pub fn write(file: &DfuseFile) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    out.extend_from_slice(b"DfuSe");
    out.push(0x01);
    put_u32(&mut out, 0); // DFUImageSize, set below
    out.push(u8::try_from(file.targets.len()).map_err(|_| "more than 255 targets")?);
    for t in &file.targets {
        let name = t.name.as_bytes();
        if name.len() >= TARGET_NAME_LEN {
            return Err(format!("target name of {} bytes: at most {}", name.len(), TARGET_NAME_LEN - 1));
        }
        out.extend_from_slice(b"Target");
        out.push(t.alternate_setting);
        put_u32(&mut out, u32::from(!name.is_empty()));
        let mut padded = [0u8; TARGET_NAME_LEN];
        padded[..name.len()].copy_from_slice(name);
        out.extend_from_slice(&padded);
        let size: usize = t.elements.iter().map(|e| 8 + e.data.len()).sum();
        put_u32(&mut out, u32::try_from(size).map_err(|_| "target over 4 GiB")?);
        put_u32(&mut out, t.elements.len() as u32);
        for e in &t.elements {
            put_u32(&mut out, e.address);
            put_u32(&mut out, e.data.len() as u32);
            out.extend_from_slice(&e.data);
        }
    }
    let image_size = u32::try_from(out.len()).map_err(|_| "file over 4 GiB")?;
    out[6..10].copy_from_slice(&image_size.to_le_bytes());
    for v in [file.device_release, file.product_id, file.vendor_id, DFUSE_BCD_DFU] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(b"UFD");
    out.push(SUFFIX_LEN as u8);
    // DFU 1.1 appendix B: the CRC-32 register's content without the final inversion.
    let crc = !crc32(&out);
    put_u32(&mut out, crc);
    Ok(out)
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}
fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

/// Reads a DfuSe file, checking the suffix CRC and that every size adds up; the error says what
/// is wrong and where.
pub fn parse(bytes: &[u8]) -> Result<DfuseFile, String> {
    if bytes.len() < PREFIX_LEN + SUFFIX_LEN {
        return Err(format!("{} bytes: too short for a DfuSe file", bytes.len()));
    }
    let (body, suffix) = bytes.split_at(bytes.len() - SUFFIX_LEN);
    if &suffix[8..11] != b"UFD" || suffix[11] as usize != SUFFIX_LEN {
        return Err("no DFU suffix (\"UFD\", length 16) at the end".into());
    }
    let crc_stored = u32_at(suffix, 12);
    let crc = !crc32(&bytes[..bytes.len() - 4]);
    if crc != crc_stored {
        return Err(format!("DFU suffix CRC {crc_stored:#010x}, the file's bytes give {crc:#010x}: damaged"));
    }
    if u16_at(suffix, 6) != DFUSE_BCD_DFU {
        return Err(format!("bcdDFU {:#06x}: not a DfuSe file (0x011a)", u16_at(suffix, 6)));
    }
    if &body[..5] != b"DfuSe" || body[5] != 0x01 {
        return Err("no DfuSe prefix (\"DfuSe\", version 1)".into());
    }
    if u32_at(body, 6) as usize != body.len() {
        return Err(format!("prefix says {} bytes before the suffix, the file has {}", u32_at(body, 6), body.len()));
    }
    let n_targets = body[10] as usize;
    let mut at = PREFIX_LEN;
    let mut targets = Vec::with_capacity(n_targets);
    for k in 0..n_targets {
        if body.len() < at + TARGET_PREFIX_LEN || &body[at..at + 6] != b"Target" {
            return Err(format!("target {k}: no target prefix at byte {at}"));
        }
        let alternate_setting = body[at + 6];
        let named = u32_at(body, at + 7) != 0;
        let raw_name = &body[at + 11..at + 11 + TARGET_NAME_LEN];
        let name_len = raw_name.iter().position(|&c| c == 0).unwrap_or(TARGET_NAME_LEN);
        let name = if named { String::from_utf8_lossy(&raw_name[..name_len]).into_owned() } else { String::new() };
        let size = u32_at(body, at + 266) as usize;
        let n_elements = u32_at(body, at + 270) as usize;
        at += TARGET_PREFIX_LEN;
        let end = at
            .checked_add(size)
            .filter(|&e| e <= body.len())
            .ok_or(format!("target {k}: {size} bytes past the end"))?;
        let mut elements = Vec::new();
        for j in 0..n_elements {
            if end < at + 8 {
                return Err(format!("target {k}, element {j}: its header past the target's {size} bytes"));
            }
            let address = u32_at(body, at);
            let len = u32_at(body, at + 4) as usize;
            at += 8;
            if end - at < len {
                return Err(format!("target {k}, element {j}: {len} bytes at {address:#010x} past the target's end"));
            }
            elements.push(Element { address, data: body[at..at + len].to_vec() });
            at += len;
        }
        if at != end {
            return Err(format!("target {k}: {} bytes after its {n_elements} elements", end - at));
        }
        targets.push(Target { alternate_setting, name, elements });
    }
    if at != body.len() {
        return Err(format!("{} bytes after the last target", body.len() - at));
    }
    Ok(DfuseFile {
        vendor_id: u16_at(suffix, 4),
        product_id: u16_at(suffix, 2),
        device_release: u16_at(suffix, 0),
        targets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> DfuseFile {
        DfuseFile::for_st_bootloader(0x0800_0000, (0..=255u8).cycle().take(1000).collect(), "marg-hw 0.4.0")
    }

    #[test]
    fn layout_is_the_one_um0391_gives() {
        let bytes = write(&sample()).unwrap();
        assert_eq!(bytes.len(), 11 + 274 + 8 + 1000 + 16);
        assert_eq!(&bytes[..6], b"DfuSe\x01");
        assert_eq!(u32_at(&bytes, 6) as usize, bytes.len() - 16);
        assert_eq!(bytes[10], 1);
        assert_eq!(&bytes[11..17], b"Target");
        assert_eq!(u32_at(&bytes, 11 + 266), 1008, "dwTargetSize: the element with its header");
        assert_eq!(u32_at(&bytes, 11 + 274), 0x0800_0000);
        let s = &bytes[bytes.len() - 16..];
        assert_eq!(s[..12], [0xFF, 0xFF, 0x11, 0xDF, 0x83, 0x04, 0x1A, 0x01, b'U', b'F', b'D', 16]);
    }

    #[test]
    fn round_trip() {
        let f = sample();
        assert_eq!(parse(&write(&f).unwrap()).unwrap(), f);
    }

    #[test]
    fn damage_is_named() {
        let good = write(&sample()).unwrap();
        let mut flipped = good.clone();
        flipped[500] ^= 1;
        assert!(parse(&flipped).unwrap_err().contains("CRC"));
        assert!(parse(&good[..good.len() - 1]).unwrap_err().contains("suffix"));
        assert!(parse(&good[..20]).is_err());
        // Sizes that do not add up, with a valid CRC: the element claims more than the target holds.
        let mut f = good[..good.len() - 16].to_vec();
        let at = 11 + 274 + 4;
        f[at..at + 4].copy_from_slice(&2000u32.to_le_bytes());
        f.extend_from_slice(&good[good.len() - 16..good.len() - 4]);
        let crc = !crc32(&f);
        f.extend_from_slice(&crc.to_le_bytes());
        assert!(parse(&f).unwrap_err().contains("past the target's end"));
    }

    #[test]
    fn names_too_long_are_refused() {
        let mut f = sample();
        f.targets[0].name = "x".repeat(255);
        assert!(write(&f).is_err());
    }
}
