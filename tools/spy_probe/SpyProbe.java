/*
 * SpyProbe - lcm-spy (lcm.spy.Spy, the same class /usr/bin/lcm-spy starts) with a window onto its
 * own channel table: every PERIOD ms it writes what the table shows, one row per channel, to a
 * TSV file (written to FILE.tmp, then renamed), so a script can check what a user sees:
 *
 *   channel  type  num_msgs  hz  undecodable  x  y  box
 *
 * type is lcm-spy's own Type cell ("?? <fingerprint>" when no class on the CLASSPATH has that
 * fingerprint), undecodable its Undecodable cell (messages whose class failed to decode them), and
 * x, y the centre of the row on the screen (for xdotool: a double click there opens the channel's
 * detail window), box the row's rectangle on the screen as X,Y,W,H (the Type cell: for checking a
 * screenshot). The first line names the columns; the last line is "#end <rows>".
 *
 *   java -cp lcm.jar:jchart2d.jar:armlcm.jar:spyprobe.jar lcm.spy.SpyProbe
 *        --lcm-url=URL --table FILE [--period MS]
 *
 * It lives in package lcm.spy because Spy keeps its table and channel list package-private.
 */
package lcm.spy;

import java.awt.Point;
import java.awt.Rectangle;
import java.io.File;
import java.io.FileWriter;
import java.io.IOException;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
    static String cell(TableModel m, int r, String col) {
        for (int c = 0; c < m.getColumnCount(); c++) {
            if (m.getColumnName(c).trim().equalsIgnoreCase(col)) {
                Object v = m.getValueAt(r, c);
                return v == null ? "" : v.toString().trim();
            }
        }
        return "";
    }

    static void dump(Spy spy, File out) {
        StringBuilder sb = new StringBuilder("channel\ttype\tnum_msgs\thz\tundecodable\tx\ty\tbox\n");
        JTable t = spy.channelTable;
        TableModel m = t.getModel();
        int n = m.getRowCount();
        Point origin = null;
        try {
            origin = t.getLocationOnScreen();
        } catch (Exception e) {
            origin = null; /* not shown yet */
        }
        for (int r = 0; r < n; r++) {
            Rectangle rc = t.getCellRect(r, 0, true);
            Rectangle tc = t.getCellRect(r, 1, true);
            int x = origin == null ? -1 : origin.x + rc.x + rc.width / 2;
            int y = origin == null ? -1 : origin.y + rc.y + rc.height / 2;
            sb.append(cell(m, r, "Channel")).append('\t').append(cell(m, r, "Type")).append('\t')
              .append(cell(m, r, "Num Msgs")).append('\t').append(cell(m, r, "Hz")).append('\t')
              .append(cell(m, r, "Undecodable")).append('\t').append(x).append('\t').append(y).append('\t');
            if (origin == null) {
                sb.append("-1,-1,0,0\n");
            } else {
                sb.append(origin.x + tc.x).append(',').append(origin.y + tc.y).append(',').append(tc.width)
                  .append(',').append(tc.height).append('\n');
            }
        }
        sb.append("#end ").append(n).append('\n');
        File tmp = new File(out.getPath() + ".tmp");
        try (FileWriter w = new FileWriter(tmp)) {
            w.write(sb.toString());
        } catch (IOException e) {
            System.err.println("SpyProbe: " + tmp + ": " + e.getMessage());
            return;
        }
        if (!tmp.renameTo(out)) {
            System.err.println("SpyProbe: cannot rename " + tmp + " to " + out);
        }
    }

    public static void main(String[] args) throws Exception {
        String url = null;
        String table = null;
        int period = 500;
        for (int i = 0; i < args.length; i++) {
            String a = args[i];
            if (a.startsWith("--lcm-url=")) {
                url = a.substring(10);
            } else if (a.equals("--table") && i + 1 < args.length) {
                table = args[++i];
            } else if (a.equals("--period") && i + 1 < args.length) {
                period = Integer.parseInt(args[++i]);
            } else {
                System.err.println("usage: SpyProbe --lcm-url=URL --table FILE [--period MS]");
                System.exit(2);
            }
        }
        if (table == null || period < 50) {
            System.err.println("SpyProbe: --table FILE needed, --period at least 50 ms");
            System.exit(2);
        }
        final Spy spy = new Spy(url);
        final File out = new File(table);
        final int p = period;
        Thread th = new Thread(() -> {
            while (true) {
                try {
                    SwingUtilities.invokeAndWait(() -> dump(spy, out));
                    Thread.sleep(p);
                } catch (InterruptedException e) {
                    return;
                } catch (Exception e) {
                    System.err.println("SpyProbe: " + e);
                }
            }
        }, "spy-probe");
        th.setDaemon(true);
        th.start();
    }
}
