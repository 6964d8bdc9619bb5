// Validates the ServiceMonitors on standard input (a JSON array) with
// prometheus-operator's validators (patterns, enums, required fields).
import { ServiceMonitor } from "@kubernetes-models/prometheus-operator/monitoring.coreos.com/v1/ServiceMonitor";

let input = "";
for await (const chunk of process.stdin) input += chunk;
const monitors = JSON.parse(input);
if (monitors.length === 0) {
  console.log("no ServiceMonitor");
  process.exit(1);
}
for (const m of monitors) new ServiceMonitor(m).validate();
