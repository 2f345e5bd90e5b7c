/* xdnd_drop: drops files on an X window the way a file manager does, by
 * the XDND protocol (version 5), for the editor's tests under Xvfb:
 *
 *   xdnd_drop WINDOW X Y FILE...
 *
 * WINDOW is the target's id (as xdotool prints it), X,Y the drop point in
 * the window. The files are offered as text/uri-list. Exits 0 once the
 * target says the drop is finished and accepted, 1 on a refusal or after
 * 10 s without an answer, 2 on bad arguments. */
#define _DEFAULT_SOURCE
#include <X11/Xatom.h>
#include <X11/Xlib.h>
#include <limits.h>
#include <poll.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static Display *dpy;
static Atom a_aware, a_enter, a_position, a_status, a_drop, a_finished, a_copy, a_selection,
    a_uri_list;

static void send_message(Window to, Atom type, long l0, long l1, long l2, long l3, long l4)
{
    XEvent ev = {0};
    ev.xclient.type = ClientMessage;
    ev.xclient.window = to;
    ev.xclient.message_type = type;
    ev.xclient.format = 32;
    ev.xclient.data.l[0] = l0;
    ev.xclient.data.l[1] = l1;
    ev.xclient.data.l[2] = l2;
    ev.xclient.data.l[3] = l3;
    ev.xclient.data.l[4] = l4;
    XSendEvent(dpy, to, False, NoEventMask, &ev);
    XFlush(dpy);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The next event, waiting until `deadline`; false when none came. */
static bool next_event(XEvent *ev, double deadline)
{
    while (!XPending(dpy)) {
        double left = deadline - now();
        if (left <= 0)
            return false;
        struct pollfd fd = {ConnectionNumber(dpy), POLLIN, 0};
        poll(&fd, 1, (int)(left * 1000) + 1);
    }
    XNextEvent(dpy, ev);
    return true;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: xdnd_drop WINDOW X Y FILE...\n");
        return 2;
    }
    dpy = XOpenDisplay(NULL);
    if (!dpy) {
        fprintf(stderr, "xdnd_drop: cannot open the display\n");
        return 2;
    }
    Window target = (Window)strtoul(argv[1], NULL, 0), root = DefaultRootWindow(dpy), child;
    int x = atoi(argv[2]), y = atoi(argv[3]), rx, ry;
    if (!XTranslateCoordinates(dpy, target, root, x, y, &rx, &ry, &child)) {
        fprintf(stderr, "xdnd_drop: no window %s\n", argv[1]);
        return 2;
    }
    a_aware = XInternAtom(dpy, "XdndAware", False);
    a_enter = XInternAtom(dpy, "XdndEnter", False);
    a_position = XInternAtom(dpy, "XdndPosition", False);
    a_status = XInternAtom(dpy, "XdndStatus", False);
    a_drop = XInternAtom(dpy, "XdndDrop", False);
    a_finished = XInternAtom(dpy, "XdndFinished", False);
    a_copy = XInternAtom(dpy, "XdndActionCopy", False);
    a_selection = XInternAtom(dpy, "XdndSelection", False);
    a_uri_list = XInternAtom(dpy, "text/uri-list", False);

    /* the target's protocol version, from its XdndAware */
    Atom type;
    int format;
    unsigned long n, after;
    unsigned char *prop = NULL;
    long version = 0;
    if (XGetWindowProperty(dpy, target, a_aware, 0, 1, False, XA_ATOM, &type, &format, &n,
                           &after, &prop) == Success && prop && n == 1)
        version = (long)*(Atom *)prop;
    if (prop)
        XFree(prop);
    if (version < 1) {
        fprintf(stderr, "xdnd_drop: window %s takes no drops (no XdndAware)\n", argv[1]);
        return 1;
    }
    if (version > 5)
        version = 5;

    /* the files as a uri list: file:// URIs, CRLF after each */
    char list[16384] = "";
    size_t len = 0;
    for (int i = 4; i < argc; i++) {
        char abs[PATH_MAX];
        const char *p = argv[i][0] == '/' ? argv[i] : realpath(argv[i], abs) ? abs : argv[i];
        len += (size_t)snprintf(list + len, sizeof list - len, "file://%s\r\n", p);
        if (len >= sizeof list) {
            fprintf(stderr, "xdnd_drop: too many files\n");
            return 2;
        }
    }

    Window source = XCreateSimpleWindow(dpy, root, 0, 0, 1, 1, 0, 0, 0);
    XSetSelectionOwner(dpy, a_selection, source, CurrentTime);
    send_message(target, a_enter, (long)source, version << 24, (long)a_uri_list, 0, 0);
    send_message(target, a_position, (long)source, 0, ((long)rx << 16) | (ry & 0xffff),
                 CurrentTime, (long)a_copy);
    double deadline = now() + 10.0;
    bool dropped = false;
    XEvent ev;
    while (next_event(&ev, deadline)) {
        if (ev.type == ClientMessage && ev.xclient.message_type == a_status && !dropped) {
            if (!(ev.xclient.data.l[1] & 1)) {
                fprintf(stderr, "xdnd_drop: the window refuses the drop\n");
                return 1;
            }
            send_message(target, a_drop, (long)source, 0, CurrentTime, 0, 0);
            dropped = true;
        } else if (ev.type == SelectionRequest) {
            /* the target asks for the data: the list, on its property */
            XSelectionRequestEvent *rq = &ev.xselectionrequest;
            XEvent reply = {0};
            reply.xselection.type = SelectionNotify;
            reply.xselection.requestor = rq->requestor;
            reply.xselection.selection = rq->selection;
            reply.xselection.target = rq->target;
            reply.xselection.time = rq->time;
            reply.xselection.property = None;
            if (rq->target == a_uri_list) {
                XChangeProperty(dpy, rq->requestor, rq->property, a_uri_list, 8,
                                PropModeReplace, (unsigned char *)list, (int)len);
                reply.xselection.property = rq->property;
            }
            XSendEvent(dpy, rq->requestor, False, NoEventMask, &reply);
            XFlush(dpy);
        } else if (ev.type == ClientMessage && ev.xclient.message_type == a_finished) {
            /* bit 0 says accepted; GLFW 3.3 sends the length of the list
             * there instead, so any non-zero value is taken as accepted */
            bool ok = version < 5 || ev.xclient.data.l[1] != 0;
            XCloseDisplay(dpy);
            if (!ok)
                fprintf(stderr, "xdnd_drop: the window did not take the drop\n");
            return ok ? 0 : 1;
        }
    }
    fprintf(stderr, "xdnd_drop: no answer from window %s in 10 s\n", argv[1]);
    return 1;
}
