// Several files dropped (or picked) at once: grouped by the session id in their LOG_START
// (`shared/session-groups.ts`), the first session is opened (in the Recordings and the Limbs tab)
// and every session of the drop is listed here with the files it holds, one click opening
// another. One file, or files of one session only, open as they are.
import { html, render } from 'lit-html';
import { groupBySession, NO_SESSION, type SessionGroup, sessionGroupLabel, sessionIdText } from '../shared/session-groups';
import { setHook } from '../shared/test-hooks';
import type { WorkerClient } from '../shared/worker-client';
import type { RecordingsProtocol } from './recording-messages';

interface DroppedSession {
  readonly group: SessionGroup;
  readonly files: File[];
}

export class DroppedSessions {
  private sessions: DroppedSession[] = [];
  private shown = 0;

  constructor(
    private readonly el: HTMLElement,
    private readonly worker: WorkerClient<RecordingsProtocol>,
    /** Opens the files of one session (Recordings and Limbs tab). */
    private readonly open: (files: File[]) => Promise<void>,
  ) {}

  /** Files that came in together: open their first session, list the others. */
  async drop(files: File[]): Promise<void> {
    let ids: number[];
    try {
      ids = files.length > 1 ? await this.worker.request('session-ids', { files }) : [NO_SESSION];
    } catch {
      ids = files.map(() => NO_SESSION); // the worker failed (it says so): open them together as before
    }
    this.sessions = groupBySession(ids).map((group) => ({ group, files: group.files.map((i) => files[i]) }));
    setHook(
      'droppedSessions',
      this.sessions
        .map(
          (s) => `${s.group.sessionId === NO_SESSION ? 'none' : sessionIdText(s.group.sessionId)}:${s.files.map((f) => f.name).join('+')}`,
        )
        .join(' '),
    );
    await this.show(0);
  }

  private async show(i: number): Promise<void> {
    this.shown = i;
    this.render();
    await this.open(this.sessions[i].files);
  }

  private render(): void {
    render(
      this.sessions.length > 1
        ? html`<h2>Sessions in the files dropped</h2>${this.sessions.map(
            (
              s,
              i,
            ) => html`<div class="readout-row" data-session=${s.group.sessionId === NO_SESSION ? 'none' : sessionIdText(s.group.sessionId)}>
              <span>${sessionGroupLabel(s.group)}: ${s.files.map((f) => f.name).join(', ')}</span>
              ${
                i === this.shown
                  ? html`<span class="muted">shown</span>`
                  : html`<button type="button" data-action="open-session" @click=${() => void this.show(i)}>Open</button>`
              }</div>`,
          )}`
        : html``,
      this.el,
    );
  }
}
