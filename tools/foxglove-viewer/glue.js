// In-memory stand-ins for Foxglove Studio's app configuration and layout storage, and the
// App mounted with the local MCAP and the Foxglove WebSocket data sources (studio-base 1.48.0 exports on `self`).
(async function main() {
  const settings = new Map([
    ["telemetry.telemetryEnabled", false],
    ["telemetry.crashReportingEnabled", false],
    ["updates.enabled", false],
    ["hideSignInPrompt", true],
    ["ui.open-dialog-startup", false],
    ["launchPreference", "web"],
    ["colorScheme", "dark"],
    ["timezone", "UTC"],
    ["time.format", "SEC"],
  ]);
  const listeners = new Map();
  const appConfiguration = {
    get: (key) => settings.get(key),
    set: async (key, value) => {
      settings.set(key, value);
      for (const cb of listeners.get(key) ?? []) cb(value);
    },
    addChangeListener: (key, cb) => {
      if (!listeners.has(key)) listeners.set(key, new Set());
      listeners.get(key).add(cb);
    },
    removeChangeListener: (key, cb) => listeners.get(key)?.delete(cb),
  };

  const layoutData = await (await fetch("layout.json")).json();
  const now = new Date(0).toISOString();
  const layouts = new Map();
  layouts.set("whipple", {
    id: "whipple",
    name: "whipple-rig",
    permission: "CREATOR_WRITE",
    baseline: { data: layoutData, savedAt: now },
    working: undefined,
    syncInfo: undefined,
  });
  const key = (ns, id) => ns + "/" + id;
  const store = new Map([[key("local", "whipple"), layouts.get("whipple")]]);
  const layoutStorage = {
    list: async (ns) => [...store.entries()].filter(([k]) => k.startsWith(ns + "/")).map(([, v]) => v),
    get: async (ns, id) => store.get(key(ns, id)),
    put: async (ns, layout) => { store.set(key(ns, layout.id), layout); return layout; },
    delete: async (ns, id) => { store.delete(key(ns, id)); },
    importLayouts: async () => {},
    migrateUnnamespacedLayouts: async () => {},
  };
  localStorage.setItem(
    "studio.profile-data",
    JSON.stringify({
      currentLayoutId: "whipple",
      onboarding: { settingsTooltipShownForPanelTypes: ["3D"] },
    }),
  );

  await self.initI18n();
  const app = React.createElement(self.App, {
    deepLinks: [location.href], // ?ds=foxglove-websocket&ds.url=ws://... opens a live run
    dataSources: [new self.McapLocalDataSourceFactory(), new self.FoxgloveWebSocketDataSourceFactory()],
    appConfiguration,
    layoutStorage,
    extensionLoaders: [],
    enableLaunchPreferenceScreen: false,
    enableGlobalCss: true,
  });
  ReactDOM.render(app, document.getElementById("root"));
  self.__whippleMounted = true;
})().catch((err) => { self.__whippleError = String(err && err.stack || err); console.error(err); });
