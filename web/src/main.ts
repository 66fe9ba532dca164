// App shell: the four tabs (each in its folder: recordings/, live/, calibration/, limbs/; what
// they share in shared/), switching between them, the ways files come in (the bundled demo,
// drag and drop anywhere, the file picker), and the built app's offline worker and update prompt.
import './style.css';
import { CalibrationWizard } from './calibration/wizard';
import { LimbView } from './limbs/limb-view';
import { LiveView } from './live/live-view';
import { DroppedSessions } from './recordings/dropped-sessions';
import type { RecordingsProtocol } from './recordings/recording-messages';
import { RecordingsView } from './recordings/recordings-view';
import { startAppUpdates } from './shared/app-update';
import { byId } from './shared/dom';
import type { Tab, TabId } from './shared/tab';
import { setHook } from './shared/test-hooks';
import { WorkerClient } from './shared/worker-client';

// Under the site's base path (`npm run build -- --base /marg/`).
const DEMO_URL = new URL(`${import.meta.env.BASE_URL}demo/DEMO0001.BIN`, location.href).href;
const DEMO_CREDIT =
  'Demo: BROAD trial 01, Laidig, Caruso, Cereatti, Seel, “BROAD—A Benchmark for Robust Inertial Orientation Estimation”, ' +
  'Data 6(7):72, 2021, CC BY 4.0 (cut to 120 s, every 3rd sample, written as a module log).';

const fusionWorker = new WorkerClient<RecordingsProtocol>(
  'fusion worker',
  () => new Worker(new URL('./recordings/fusion-worker.ts', import.meta.url), { type: 'module' }),
  (message) => recordings.workerFailed(message),
);
const recordings = new RecordingsView(fusionWorker);
const live = new LiveView();
const calibration = new CalibrationWizard(() => live.channel());
const limbs = new LimbView(live);
// For npm run bench:live.
Object.assign(window, { margLive: live, margLimbs: limbs });
void fusionWorker.request('version', {}).then((v) => setHook('wasmVersion', v));

const tabs: Record<TabId, Tab> = { recording: recordings, live, calibration, limbs };

function showTab(shown: TabId) {
  for (const id of Object.keys(tabs) as TabId[]) {
    byId(`${id}-view`).hidden = id !== shown;
    byId(`tab-${id}`).setAttribute('aria-selected', String(id === shown));
    if (id !== shown) tabs[id].hide();
  }
  tabs[shown].show();
  setHook('tab', shown);
}
for (const id of Object.keys(tabs) as TabId[]) byId(`tab-${id}`).onclick = () => showTab(id);

live.onOpenRecording = (files) => {
  showTab('recording');
  void openFiles(files);
};

/** Open the files of one session (e.g. the SD logs of three modules) in the Recordings and Limbs tabs. */
async function openSession(files: File[]) {
  byId('credit').textContent = '';
  limbs.setFiles(files);
  await recordings.open(files.map((f) => f.name).join(' + '), { files: files.map((file) => ({ name: file.name, file })) });
}
const dropped = new DroppedSessions(byId('dropped-sessions'), fusionWorker, openSession);

/** Open files that came in together: grouped by session id, the first session opened, the others listed. */
async function openFiles(files: FileList | File[]) {
  const list = Array.from(files);
  if (list.length) await dropped.drop(list);
}

byId('open-file', HTMLInputElement).onchange = (e) => openFiles((e.target as HTMLInputElement).files ?? []);
document.addEventListener('dragover', (e) => {
  e.preventDefault();
  document.body.classList.add('dropping');
});
document.addEventListener('dragleave', () => document.body.classList.remove('dropping'));
document.addEventListener('drop', (e) => {
  e.preventDefault();
  document.body.classList.remove('dropping');
  if (e.dataTransfer?.files.length) {
    showTab('recording');
    openFiles(e.dataTransfer.files);
  }
});

startAppUpdates(() => live.reloadWouldLose());

byId('credit').textContent = DEMO_CREDIT;
recordings.open('DEMO0001.BIN (BROAD trial 01, slow rotation)', { url: DEMO_URL });
