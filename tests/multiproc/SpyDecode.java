// What lcm-spy shows, without its window: every message on the bus decoded the way lcm-spy decodes it
// (lcm.spy.LCMTypeDatabase finds the types on CLASSPATH by fingerprint; the class's DataInput constructor decodes),
// counted per channel. Runs until SIGTERM/SIGINT or --seconds, then prints one line per channel and exits 1 if a
// channel had a message whose fingerprint no type on CLASSPATH knows or that failed to decode, or if a channel
// named with --expect never appeared.
//
//   CLASSPATH=cocarry_types.jar:/usr/share/java/lcm.jar java SpyDecode.java [--seconds S] [--expect CH,CH,...]
//       [--ignore REGEX] [--lcm-url URL]
import java.io.DataInput;
import java.io.IOException;
import java.lang.reflect.Constructor;
import java.util.Map;
import java.util.TreeMap;
import java.util.concurrent.CountDownLatch;
import java.util.concurrent.TimeUnit;
import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;
import lcm.spy.LCMTypeDatabase;

public class SpyDecode implements LCMSubscriber {
  static final class Count {
    long decoded, unknown, failed;
    String type = "?", lastError = "";
  }

  final LCMTypeDatabase types = new LCMTypeDatabase();
  final Map<String, Count> counts = new TreeMap<>();
  String ignore = "LCM_SELF_TEST";

  @Override
  public synchronized void messageReceived(LCM lcm, String channel, LCMDataInputStream ins) {
    if (channel.matches(ignore)) return;
    Count c = counts.computeIfAbsent(channel, k -> new Count());
    try {
      long fingerprint = ins.readLong();  // as lcm-spy: the fingerprint, then back to the start for the decoder
      ins.reset();
      Class<?> cls = types.getClassByFingerprint(fingerprint);
      if (cls == null) {
        c.unknown++;
        c.lastError = String.format("fingerprint %016x not on CLASSPATH", fingerprint);
        return;
      }
      Constructor<?> ctor = cls.getConstructor(DataInput.class);
      ctor.newInstance(ins);
      c.type = cls.getName();
      c.decoded++;
    } catch (Exception e) {
      c.failed++;
      Throwable t = e.getCause() != null ? e.getCause() : e;
      c.lastError = t.getClass().getSimpleName() + ": " + t.getMessage();
    }
  }

  public static void main(String[] args) throws Exception {
    double seconds = 0;
    String expect = "", url = null;
    SpyDecode spy = new SpyDecode();
    for (int i = 0; i < args.length; i++) {
      switch (args[i]) {
        case "--seconds": seconds = Double.parseDouble(args[++i]); break;
        case "--expect": expect = args[++i]; break;
        case "--ignore": spy.ignore = args[++i]; break;
        case "--lcm-url": url = args[++i]; break;
        default: System.err.println("SpyDecode: unknown argument " + args[i]); System.exit(2);
      }
    }
    LCM lcm = url == null ? new LCM() : new LCM(url);
    lcm.subscribeAll(spy);
    System.out.println("SpyDecode: listening (types on CLASSPATH found by lcm.spy.LCMTypeDatabase)");
    System.out.flush();
    CountDownLatch done = new CountDownLatch(1);  // never counted down: --seconds or a signal ends the wait
    final String expected = expect;
    // SIGTERM/SIGINT: report from the shutdown hook and halt (System.exit inside a hook would wait for itself).
    Runtime.getRuntime().addShutdownHook(new Thread(() -> Runtime.getRuntime().halt(spy.report(expected))));
    if (seconds > 0) done.await((long) (seconds * 1000), TimeUnit.MILLISECONDS);
    else done.await();
    System.exit(spy.report(expected));
  }

  boolean reported = false;

  synchronized int report(String expect) {
    if (reported) return 0;
    reported = true;
    int bad = 0;
    System.out.printf("%-20s %-32s %10s %8s %8s%n", "channel", "type", "decoded", "unknown", "failed");
    for (Map.Entry<String, Count> e : counts.entrySet()) {
      Count c = e.getValue();
      System.out.printf("%-20s %-32s %10d %8d %8d %s%n", e.getKey(), c.type, c.decoded, c.unknown, c.failed,
          c.lastError.isEmpty() ? "" : "(" + c.lastError + ")");
      if (c.unknown > 0 || c.failed > 0) bad++;
    }
    for (String ch : expect.split(",")) {
      if (ch.isEmpty()) continue;
      Count c = counts.get(ch);
      if (c == null || c.decoded == 0) {
        System.out.println("SpyDecode: expected channel " + ch + " never decoded");
        bad++;
      }
    }
    System.out.println(bad == 0 ? "SpyDecode: every message decoded" : "SpyDecode: FAILED (" + bad + " problems)");
    System.out.flush();
    return bad == 0 ? 0 : 1;
  }
}
