# The workstation's host of a two-host system (docs/two-hosts.md): the learner shipping the models in ./models/
# (lift.json, carry.json, lower.json: `cocarry-learner --logs DIR --out models/`) to the robot, lcm-logger recording
# every channel to ./workstation.lcmlog, and lcm-spy (cocarry-spy) on a virtual display (xvfb-run; drop xvfb-run on a
# desktop). Run from the folder holding models/, on the workstation, or here in the workstation's namespace:
#   cocarry-twohost workstation cocarry-launch config/twohost/workstation.yaml --url 'udpm://239.255.76.67:7667?ttl=1' --allow-network
# The stock tools have no --allow-network: a URL is all they need (LCM itself has no ttl policy).
processes:
  - name: lcm-logger
    cmd: [lcm-logger, --quiet, "--lcm-url=udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304", -f,
          workstation.lcmlog]
    wait_health: false
  - name: cocarry-learner
    cmd: [cocarry-learner, --models, models, --publish, --republish-s, "0.5",
          --lcm-url, "udpm://239.255.76.67:7667?ttl=1", --allow-network]
  - name: lcm-spy
    cmd: [xvfb-run, -a, cocarry-spy, --lcm-url, "udpm://239.255.76.67:7667?ttl=1"]
    wait_health: false
    critical: false
