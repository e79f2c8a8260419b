// Foxglove Studio's app, as its web build mounts it, with two things of this page's own:
// settings kept in memory, and a layout storage holding one layout, the file served at
// layout.json. The URL's `layoutId=dock` selects it and `ds=foxglove-websocket&ds.url=...`
// opens the connection, as a Foxglove deep link does.
(async () => {
  const layoutData = await (await fetch("layout.json")).json();

  // Foxglove Studio 1.48 has the Image panel of today's app behind this setting.
  const settings = new Map(Object.entries({
    enableNewImagePanel: true,
    launchPreference: "web",
    hideSignInPrompt: true,
    "telemetry.telemetryEnabled": false,
    "telemetry.crashReportingEnabled": false,
    "updates.enabled": false,
  }));
  const listeners = new Map();
  const appConfiguration = {
    get: (key) => settings.get(key),
    set: async (key, value) => {
      settings.set(key, value);
      for (const cb of listeners.get(key) ?? []) cb(value);
    },
    addChangeListener: (key, cb) => listeners.set(key, [...(listeners.get(key) ?? []), cb]),
    removeChangeListener: (key, cb) =>
      listeners.set(key, (listeners.get(key) ?? []).filter((other) => other !== cb)),
  };

  const layouts = new Map([["dock", {
    id: "dock",
    name: "dock",
    permission: "CREATOR_WRITE",
    baseline: { data: layoutData, savedAt: new Date().toISOString() },
    working: undefined,
    syncInfo: undefined,
  }]]);
  const layoutStorage = {
    list: async () => [...layouts.values()],
    get: async (_namespace, id) => layouts.get(id),
    put: async (_namespace, layout) => { layouts.set(layout.id, layout); return layout; },
    delete: async (_namespace, id) => { layouts.delete(id); },
    importLayouts: async () => {},
  };

  await initI18n();
  ReactDOM.render(React.createElement(App, {
    deepLinks: [window.location.href],
    appConfiguration,
    dataSources: [new FoxgloveWebSocketDataSourceFactory()],
    layoutStorage,
    extensionLoaders: [],
    enableGlobalCss: true,
  }), document.getElementById("root"));
})();
