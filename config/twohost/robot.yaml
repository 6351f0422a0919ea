# The robot's host of a two-host system (docs/two-hosts.md): the plant (or the hardware bridge in its place), the
# observer and the controller. Run on the robot's computer, or here in the robot's namespace of cocarry-twohost:
#   cocarry-twohost robot cocarry-launch config/twohost/robot.yaml --url 'udpm://239.255.76.67:7667?ttl=1' --allow-network
# The controller waits for models (GMM_MODEL) from the workstation's learner and then reproduces the task; until
# they come, and whenever the workstation goes away, the robot runs on what it has (the plant's watchdog holds it if
# the controller stops). Every process needs the ttl=1 URL and --allow-network (README, "Bus security").
processes:
  - name: cocarry-plant
    cmd: [cocarry-plant, --clock, realtime, --people, follow, --script-start-s, "0",
          --lcm-url, "udpm://239.255.76.67:7667?ttl=1", --allow-network]
  - name: cocarry-observer
    cmd: [cocarry-observer, --lcm-url, "udpm://239.255.76.67:7667?ttl=1", --allow-network]
  - name: cocarry-controller
    cmd: [cocarry-controller, --mode, reproduce, --wait-for-models,
          --lcm-url, "udpm://239.255.76.67:7667?ttl=1", --allow-network]
