// A module in its ROM bootloader, reached through Chrome's WebUSB: the DFU interface's
// "@Internal Flash" alternate setting, its memory layout and wTransferSize, and the control
// transfers of dfuse-client.ts. Only the structural subset of WebUSB's USBDevice that is used
// is typed here.
import { type DfuControl, parseMemoryLayout, type Sector } from './dfuse-client';

/** The STM32 ROM bootloader in DFU mode (AN3156 §4). */
export const STM32_DFU_FILTER = { vendorId: 0x0483, productId: 0xdf11 } as const;

type Setup = {
  requestType: 'standard' | 'class' | 'vendor';
  recipient: 'device' | 'interface' | 'endpoint' | 'other';
  request: number;
  value: number;
  index: number;
};
type TransferStatus = 'ok' | 'stall' | 'babble';

export interface UsbDeviceLike {
  readonly productName?: string;
  readonly configuration: { configurationValue: number; interfaces: UsbInterfaceLike[] } | null;
  open(): Promise<void>;
  close(): Promise<void>;
  selectConfiguration(value: number): Promise<void>;
  claimInterface(n: number): Promise<void>;
  selectAlternateInterface(n: number, alt: number): Promise<void>;
  controlTransferIn(setup: Setup, length: number): Promise<{ status: TransferStatus; data?: DataView }>;
  controlTransferOut(setup: Setup, data?: BufferSource): Promise<{ status: TransferStatus }>;
}

interface UsbInterfaceLike {
  interfaceNumber: number;
  alternates: { alternateSetting: number; interfaceClass: number; interfaceSubclass: number; interfaceName: string | null }[];
}

export interface DfuDevice {
  control: DfuControl;
  /** The alternate setting's memory, e.g. "Internal Flash". */
  memoryName: string;
  sectors: Sector[];
  transferSize: number;
  close(): Promise<void>;
}

const DFU_CLASS = 0xfe;
const DFU_SUBCLASS = 0x01;
const DFU_FUNCTIONAL_DESCRIPTOR = 0x21;
const GET_DESCRIPTOR = 6;
const CONFIGURATION_DESCRIPTOR = 2;
/** AN3156: the STM32F4 bootloader's wTransferSize, when the descriptor cannot be read. */
const DEFAULT_TRANSFER_SIZE = 2048;

/** wTransferSize from the DFU functional descriptor inside the configuration descriptor (DFU 1.1 §4.1.3). */
async function transferSizeOf(device: UsbDeviceLike): Promise<number> {
  const r = await device.controlTransferIn(
    { requestType: 'standard', recipient: 'device', request: GET_DESCRIPTOR, value: CONFIGURATION_DESCRIPTOR << 8, index: 0 },
    512,
  );
  const d = r.data;
  if (r.status !== 'ok' || !d) return DEFAULT_TRANSFER_SIZE;
  for (let at = 0; at + 2 <= d.byteLength; ) {
    const length = d.getUint8(at);
    if (length < 2) break;
    if (d.getUint8(at + 1) === DFU_FUNCTIONAL_DESCRIPTOR && length >= 7 && at + 7 <= d.byteLength) return d.getUint16(at + 5, true);
    at += length;
  }
  return DEFAULT_TRANSFER_SIZE;
}

/** Opens the bootloader's internal-flash interface. Throws with a message for the user when the
 * device is not an STM32 bootloader in DFU mode. */
export async function openDfuDevice(device: UsbDeviceLike): Promise<DfuDevice> {
  await device.open();
  if (!device.configuration) await device.selectConfiguration(1);
  const config = device.configuration;
  let found: { n: number; alt: number; name: string } | undefined;
  for (const intf of config?.interfaces ?? []) {
    for (const a of intf.alternates) {
      if (a.interfaceClass === DFU_CLASS && a.interfaceSubclass === DFU_SUBCLASS && a.interfaceName?.includes('Internal Flash')) {
        found ??= { n: intf.interfaceNumber, alt: a.alternateSetting, name: a.interfaceName };
      }
    }
  }
  if (!found) {
    await device.close();
    throw new Error(
      `${device.productName ?? 'This USB device'} has no DFU interface for its internal flash: is it the module in its bootloader?`,
    );
  }
  const { n, alt, name } = found;
  await device.claimInterface(n);
  await device.selectAlternateInterface(n, alt);
  const layout = parseMemoryLayout(name);
  const transferSize = await transferSizeOf(device);
  const setup = (request: number, value: number): Setup => ({ requestType: 'class', recipient: 'interface', request, value, index: n });
  const control: DfuControl = {
    out: (request, value, data) => device.controlTransferOut(setup(request, value), data ?? new Uint8Array()),
    in: (request, value, length) => device.controlTransferIn(setup(request, value), length),
  };
  return { control, memoryName: layout.name, sectors: layout.sectors, transferSize, close: () => device.close().catch(() => undefined) };
}
