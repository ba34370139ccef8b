// memtirl-log-decode: decodes every event of an LCM log with lcm-spy's own
// type lookup (lcm.spy.LCMTypeDatabase over the classpath), so a clean run
// means lcm-spy decodes every channel of that log. Prints one line per
// channel. Exit codes are the project's one table (README.md "Exit codes",
// common/proc/include/memtirl/proc/exit.h), written out here because Java
// cannot include that header.
import java.io.DataInputStream;
import java.io.ByteArrayInputStream;
import java.io.EOFException;
import java.lang.reflect.Constructor;
import java.util.Map;
import java.util.TreeMap;

public class LogDecode {
    static final int EXIT_OK = 0, EXIT_NEGATIVE = 1, EXIT_USAGE = 64, EXIT_NOINPUT = 66, EXIT_IOERR = 74;

    static final class Counts {
        long decoded, failed, unknown;
        String type = "?";
    }

    public static void main(String[] args) throws Exception {
        if (args.length != 1 || args[0].equals("--help") || args[0].equals("-h")) {
            System.err.println("usage: memtirl-log-decode LOGFILE\n"
                + "       memtirl-log-decode --dump CHANNEL | --dump-all [--key-file FILE | --no-auth] LOGFILE\n"
                + "Decodes every event with lcm-spy's type database; prints per-channel counts.\n"
                + "--dump/--dump-all print the messages as JSON lines instead (memtirl-log-dump --help).\n"
                + "exit codes: 0 all decoded; 1 some event failed or had an unknown type, or the log\n"
                + "holds none; 64 bad command line; 66 the log cannot be opened; 74 reading it failed.\n"
                + "The meanings are the project's one table (README.md, \"Exit codes\").");
            System.exit(args.length == 1 ? EXIT_OK : EXIT_USAGE);
        }
        lcm.logging.Log log;
        try {
            log = new lcm.logging.Log(args[0], "r");
        } catch (java.io.IOException e) {
            System.err.println("memtirl-log-decode: cannot open " + args[0] + ": " + e.getMessage());
            System.exit(EXIT_NOINPUT);
            return;
        }
        lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
        Map<String, Counts> channels = new TreeMap<>();
        while (true) {
            lcm.logging.Log.Event ev;
            try {
                ev = log.readNext();
            } catch (EOFException e) {
                break;
            } catch (java.io.IOException e) {
                System.err.println("memtirl-log-decode: reading " + args[0] + " failed: " + e.getMessage());
                System.exit(EXIT_IOERR);
                return;
            }
            // LCM's own self-test packets are not application messages.
            if (ev.channel.equals("LCM_SELF_TEST"))
                continue;
            Counts c = channels.computeIfAbsent(ev.channel, k -> new Counts());
            if (ev.data.length < 8) {
                c.failed++;
                continue;
            }
            long fp = new DataInputStream(new ByteArrayInputStream(ev.data)).readLong();
            Class<?> cls = db.getClassByFingerprint(fp);
            if (cls == null) {
                c.unknown++;
                continue;
            }
            c.type = cls.getName();
            try {
                Constructor<?> ctor = cls.getConstructor(byte[].class);
                ctor.newInstance((Object) ev.data);
                c.decoded++;
            } catch (Exception e) {
                c.failed++;
            }
        }
        boolean ok = !channels.isEmpty();
        for (Map.Entry<String, Counts> e : channels.entrySet()) {
            Counts c = e.getValue();
            System.out.printf("%-22s %-34s decoded %d  failed %d  unknown-type %d%n", e.getKey(),
                              c.type, c.decoded, c.failed, c.unknown);
            ok &= c.failed == 0 && c.unknown == 0;
        }
        if (channels.isEmpty())
            System.out.println("memtirl-log-decode: the log holds no events");
        System.exit(ok ? EXIT_OK : EXIT_NEGATIVE);
    }
}
