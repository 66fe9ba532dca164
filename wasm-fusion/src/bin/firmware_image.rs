//! Firmware image files for the module's programmers (firmware/build.sh, scripts/flash.sh):
//!   firmware_image dfuse --address 0x08000000 [--name NAME] IMAGE.bin OUT.dfu
//!       the raw image as a DfuSe file for the STM32's ROM bootloader (dfu-util, STM32CubeProgrammer)
//!   firmware_image check FILE.dfu
//!       reads a DfuSe file back: its device ids and each element's address and size; exit 1 if damaged
use std::process::exit;

use wasm_fusion::firmware_image::dfuse::{self, DfuseFile};

fn usage() -> ! {
    eprintln!(
        "usage: firmware_image dfuse --address ADDR [--name NAME] IMAGE.bin OUT.dfu | firmware_image check FILE.dfu"
    );
    exit(2)
}

fn parse_address(s: &str) -> Result<u32, String> {
    let hex = s.strip_prefix("0x").or_else(|| s.strip_prefix("0X"));
    match hex {
        Some(h) => u32::from_str_radix(h, 16),
        None => s.parse(),
    }
    .map_err(|_| format!("--address {s}: not a 32-bit address (e.g. 0x08000000)"))
}

fn run(args: &[String]) -> Result<(), String> {
    match args.first().map(String::as_str) {
        Some("dfuse") => {
            let (mut address, mut name, mut files) = (None, String::new(), Vec::new());
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--address" => address = Some(parse_address(it.next().ok_or("--address needs a value")?)?),
                    "--name" => name = it.next().ok_or("--name needs a value")?.clone(),
                    _ => files.push(a.clone()),
                }
            }
            let [input, output] = files.as_slice() else { usage() };
            let address = address.ok_or("--address is required (0x08000000: the start of the internal flash)")?;
            let data = std::fs::read(input).map_err(|e| format!("{input}: {e}"))?;
            if data.is_empty() {
                return Err(format!("{input}: empty image"));
            }
            let bytes = dfuse::write(&DfuseFile::for_st_bootloader(address, data, &name))?;
            std::fs::write(output, &bytes).map_err(|e| format!("{output}: {e}"))?;
            println!("{output}: DfuSe file, {} bytes, image at {address:#010x}", bytes.len());
            Ok(())
        }
        Some("check") => {
            let [_, path] = args else { usage() };
            let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
            let f = dfuse::parse(&bytes).map_err(|e| format!("{path}: {e}"))?;
            println!("{path}: DfuSe file for USB {:04x}:{:04x}, CRC ok", f.vendor_id, f.product_id);
            for t in &f.targets {
                for e in &t.elements {
                    println!(
                        "  alternate setting {} \"{}\": {} bytes at {:#010x}",
                        t.alternate_setting,
                        t.name,
                        e.data.len(),
                        e.address
                    );
                }
            }
            Ok(())
        }
        _ => usage(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(e) = run(&args) {
        eprintln!("firmware_image: {e}");
        exit(1);
    }
}
