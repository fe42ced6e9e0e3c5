#!/usr/bin/env node
'use strict';
// The agent loop of client/js/README.md: join a room, claim one drone, fly it with the search
// module until the room closes. Usage: node example_agent.js [PORT (7415)] [ROOM (default)]
const { Client } = require('./skylane_client');
const { SearchPolicy } = require('./search_policy');

async function main(port, roomName) {
  const c = new Client({ name: 'my-agent' });
  await c.connect('127.0.0.1', port);
  const room = await c.joinRoom(roomName);
  await c.claim(1);
  const policy = new SearchPolicy(room.paths, { vanishAtGoal: room.config.vanish_at_goal });
  c.on('episode_end', (e) => console.log(`episode ${e.episode}: ${e.arrived}/${e.num_drones} arrived`));
  for (let obs; (obs = await c.nextObservation()) !== null;) c.act(obs, policy.act(obs));
  await c.goodbye();
}

main(Number(process.argv[2] || 7415), process.argv[3] || 'default').catch((e) => {
  console.error(`skylane: ${e.kind || 'error'}: ${e.message}`);
  process.exit(1);
});
